"""Where the time of one excerpt query goes: the worst queries of the archive benchmark, split by phase.

    python benchmarks/profile_excerpt_query.py [--hours 30 100] [--all] [--k 10] [--threads 2] [--rounds 1]

The archive is ``benchmarks/bench_archive_scale.py``'s (``app.io.library.archive``, cached under
``$XMODAL_CACHE/archive``; an H h archive is the prefix of the largest build), laid out in this process
(:class:`app.core.dtw.excerpt.search.ExcerptDocuments`, coarse summaries computed here: the same block means
the index writes).  Queries: ``bench_excerpts.py``'s tempo-varied HDM05 windows (the worst ones; ``--all``: its
six).  Per query, on one thread:

* the brute force (the dense SIMD scan of every cell) and its nanoseconds per cell;
* the pruned search with ``profile=True``: the seed (coarse search + dense windows), the scans, and inside them
  (cycle counter, :mod:`app.core.dtw.excerpt.clock`) the coarse bound's set-up (``tails`` over every block), the
  fine bound's segments (``tail.fine_segment``, only from the blocks the coarse one lets a match start in), the rows'
  tails per visited block (and the skip test), the block kernel (whose nanoseconds per cell compare with the
  brute force's), the rows' state bookkeeping, the ends' emission and the tau updates (``separated_kth`` and
  compaction); "between": the candidates' choice, exchange and compaction between documents and Python per
  document;
* the cells with the final k-th cost given in advance (what the bound allows at best);

then on ``--threads`` threads (:func:`app.core.dtw.excerpt.threads.find_excerpts_threaded`, ``profile=True``):
wall time, the seed before the threads start, per thread its cells, CPU seconds and when it finished (the
imbalance is the gap between the first and the last), and the CPU share the process got (1.0 per thread on a
quiet machine).  The load (``uptime``) is printed before and after each archive; hits are checked against the
brute force.  The last line per archive: ``profile H h: worst W s on N threads (bar 1.5 s at 100 h)``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from app.core.dtw.excerpt.clock import PHASES  # noqa: E402
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts  # noqa: E402
from app.core.dtw.excerpt.threads import find_excerpts_threaded  # noqa: E402
from app.io.library.archive import build_archive  # noqa: E402


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def one_thread(name, q, docs, k, brute_s, want) -> float:
    c = time.process_time()
    t = time.perf_counter()
    got, stats = find_excerpts(q, docs, k, profile=True)
    wall = time.perf_counter() - t
    cpu = time.process_time() - c
    x = stats.extra
    brute_cells = stats.cells_brute_force
    print(f"  1 thread: {wall:.3f} s wall ({cpu / wall:.2f} CPU s per wall s), {stats.cells / 1e6:.1f} M cells "
          f"= {100 * stats.cells / brute_cells:.1f} % of the brute force's, tau {stats.tau:.4g}; "
          f"{'hits identical' if got == want else 'HITS DIFFER'}")
    parts = {"seed": x["seed_s"], **{p: x[f"{p}_s"] for p in PHASES}, "between documents": x["between_s"]}
    parts["scan, not in a phase"] = x["scan_s"] - sum(x[f"{p}_s"] for p in PHASES)
    print("    " + ", ".join(f"{p} {v:.3f} s ({100 * v / wall:.0f} %)" for p, v in parts.items()))
    kernel_ns = 1e9 * x["kernel_s"] / max(1, stats.cells)
    print(f"    kernel {kernel_ns:.2f} ns per pruned cell against the brute force's "
          f"{1e9 * brute_s / brute_cells:.2f} ns per cell; blocks visited {stats.columns // 8:,}, skipped "
          f"{stats.blocks_skipped:,}; rows per visited block {stats.cells / max(1, stats.columns):.1f} of {len(q)}")
    return wall


def threaded(q, docs, k, threads, want) -> float:
    c = time.process_time()
    t = time.perf_counter()
    got, stats = find_excerpts_threaded(q, docs, k, threads=threads, profile=True)
    wall = time.perf_counter() - t
    cpu = time.process_time() - c
    parts = stats.extra["threads"]
    ends = [p["end_s"] for p in parts]
    print(f"  {threads} threads: {wall:.3f} s wall ({cpu / wall:.2f} CPU s per wall s), seed "
          f"{stats.extra['seed_s']:.3f} s before the threads start, last thread done at {max(ends):.3f} s, first "
          f"at {min(ends):.3f} s; {'hits identical' if got == want else 'HITS DIFFER'}")
    for i, p in enumerate(parts):
        print(f"    thread {i}: {p['documents']} documents, {p['cells'] / 1e6:.1f} M cells, CPU {p['cpu_s']:.3f} s, "
              f"scan {p['scan_s']:.3f} s (kernel {p['kernel_s']:.3f}, bound {p['bound_s']:.3f}, "
              f"fine {p['fine_s']:.3f}), between "
              f"documents {p['between_s']:.3f} s, done at {p['end_s']:.3f} s")
    return wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=Path(os.environ.get("XMODAL_SHARED_DATA", "../shared/data")))
    parser.add_argument("--hours", type=float, nargs="*", default=[30.0, 100.0])
    parser.add_argument("--all", action="store_true", help="all six benchmark queries, not only the worst two")
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=1)
    args = parser.parse_args()
    if not (args.data / "hdm05").is_dir():
        print(f"profile_excerpt_query: {args.data}: no shared data (hdm05/) there; pass --data", file=sys.stderr)
        return 2
    from bench_excerpts import queries

    cache = Path(os.environ.get("XMODAL_CACHE", Path.home() / ".cache" / "xmodal"))
    print(f"profile_excerpt_query: {os.cpu_count()} cores; {load()}")
    archive = build_archive(args.data, hours=max(args.hours), cache=cache / "archive")
    qs = queries(args.data, 6, archive.rate)
    if not args.all:
        qs = [(name, q) for name, q in qs if "tempo varied" in name]
    find_excerpts(qs[0][1][:24], [archive.documents[0][:400]], 2)  # compile outside the timings
    for hours in sorted(args.hours):
        docs, total = [], 0
        for doc in archive.documents:
            if total >= hours * 3600 * archive.rate:
                break
            docs.append(doc)
            total += len(doc)
        prepared = ExcerptDocuments(docs)
        _ = prepared.coarse
        print(f"\narchive {total / archive.rate / 3600:.1f} h: {len(docs)} documents, {total:,} frames, "
              f"{sum(-(-m // 8) for m in prepared.lengths):,} blocks; {load()}")
        worst = 0.0
        for name, q in qs:
            for _ in range(args.rounds):
                t = time.perf_counter()
                want = brute_force_excerpts(q, prepared, args.k)
                brute_s = time.perf_counter() - t
                print(f"{name} ({len(q)} frames): brute force {brute_s:.3f} s")
                one_thread(name, q, prepared, args.k, brute_s, want)
                _, known = find_excerpts(q, prepared, args.k, tau=want[-1].cost, seed=False)
                print(f"    with the final k-th cost known in advance: {known.cells / 1e6:.1f} M cells")
                worst = max(worst, threaded(q, prepared, args.k, args.threads, want))
        print(f"profile {total / archive.rate / 3600:.1f} h: worst {worst:.3f} s on {args.threads} threads "
              f"(bar 1.5 s at 100 h); {load()}")
        del prepared
    return 0


if __name__ == "__main__":
    sys.exit(main())
