"""Cells the pruned excerpt scan computes, with the final threshold known in advance (an oracle tau), per query.

    python benchmarks/bench_excerpt_cells.py [--hours 30] [--queries 6] [--k 10] [--rows] [--match HDM05]
                                             [--tempo 3] [--cost per-frame]

The archive and the queries are ``benchmarks/bench_archive_scale.py``'s (the prefix of the cached archive, the
held-out demo windows and the two tempo-varied HDM05 windows).  Per query: the brute force's time and its k-th
cost (the oracle tau); the cells :func:`app.core.dtw.excerpt.scan.pruned_scan` computes over every document with
that tau from the start, as a share of the brute force's; the time and cells of the whole search
(:func:`find_excerpts`, seeded, one core) and its time on two threads (:func:`find_excerpts_threaded`), hits
checked against the brute force.  ``--rows``: for each query, per tenth
of the query's rows, the share of the documents' blocks computed and alive at that row with the oracle tau.
The bar (issue 25): at 100 h the worst query <= 1.5 s on two cores, so a worst query's oracle cells should be a
small share of the brute force's.  The load (``uptime``) is printed before and after.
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

from app.core.dtw.excerpt.bound import query_boxes  # noqa: E402
from app.core.dtw.excerpt.clock import PROFILE_SLOTS  # noqa: E402
from app.core.dtw.excerpt.rule import COSTS, TEMPOS, ExcerptRule  # noqa: E402
from app.core.dtw.excerpt.scan import pruned_scan  # noqa: E402
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts  # noqa: E402
from app.core.dtw.excerpt.threads import find_excerpts_threaded  # noqa: E402
from app.io.library.archive import build_archive  # noqa: E402


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def oracle_cells(q, docs: ExcerptDocuments, k: int, tau: float, rule: ExcerptRule, rows: bool = False):
    """``pruned_scan`` over every document with ``tau`` fixed from the start: (stats, CPU seconds).

    ``stats``: (3,) cells, blocks visited, blocks skipped; with ``rows`` (PROFILE_SLOTS + 2n,), the phases' cycles and the per-row counts too.
    """
    n = len(q)
    q_lo, q_hi = query_boxes(q)
    stats = np.zeros(PROFILE_SLOTS + 2 * n if rows else 3, dtype=np.int64)
    eps = float(np.finfo(np.float64).eps)
    cand = np.empty((max(docs.lengths) + 4096, 4))
    started = time.process_time()
    for index, (ct, m, (lo, hi), (f_lo, f_hi)) in enumerate(zip(docs.transposed, docs.lengths, docs.boxes,
                                                                  docs.quarters)):
        if m < rule.frames(n)[0]:
            continue
        bound = np.array([tau])
        slack = 1e-9 + 4 * (n + m) * eps
        if pruned_scan(q, ct, m, lo, hi, f_lo, f_hi, q_lo, q_hi, index, k, bound, slack, cand, 0, stats, rule.runs,
                       rule.mode, rule.gap(n)) < 0:
            raise RuntimeError("candidate buffer overflow")
    return stats, time.process_time() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "data")
    parser.add_argument("--hours", type=float, default=30.0)
    parser.add_argument("--queries", type=int, default=6)
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--rows", action="store_true", help="print the per-row profile")
    parser.add_argument("--match", default="", help="only the queries whose name holds this")
    parser.add_argument("--tempo", type=int, choices=TEMPOS, default=3)
    parser.add_argument("--cost", choices=COSTS, default="per-frame")
    args = parser.parse_args()
    from bench_excerpts import queries

    rule = ExcerptRule(args.tempo, args.cost)
    cache = Path(os.environ.get("XMODAL_CACHE", Path.home() / ".cache" / "xmodal")) / "archive"
    archive = build_archive(args.data, hours=max(args.hours, 100.0), cache=cache)
    docs, total = [], 0
    for doc in archive.documents:
        if total >= args.hours * 3600 * archive.rate:
            break
        docs.append(doc)
        total += len(doc)
    prepared = ExcerptDocuments(docs)
    print(f"archive {total / archive.rate / 3600:.2f} h: {len(docs)} documents, {total:,} frames; "
          f"{rule.describe()}, k = {args.k}; {load()}")
    warm = [(name, q) for name, q in queries(args.data, args.queries, archive.rate) if args.match in name]
    find_excerpts(warm[0][1], ExcerptDocuments(docs[:2]), args.k, rule=rule)  # compile outside the timings
    worst = 0.0
    for name, q in warm:
        t = time.perf_counter()
        want = brute_force_excerpts(q, prepared, args.k, rule)
        brute_s = time.perf_counter() - t
        tau = want[-1].cost if len(want) == args.k else np.inf
        stats, oracle_s = oracle_cells(q, prepared, args.k, tau, rule, args.rows)
        dense = len(q) * total
        t, c = time.perf_counter(), time.process_time()
        got, run = find_excerpts(q, prepared, args.k, rule=rule)
        search_s, search_cpu = time.perf_counter() - t, time.process_time() - c
        t = time.perf_counter()
        two = find_excerpts_threaded(q, prepared, args.k, threads=2, rule=rule)[0]
        threads_s = time.perf_counter() - t
        worst = max(worst, threads_s)
        same = "identical" if got == want == two else "DIFFER"
        print(f"  {name} (n = {len(q)}): brute {brute_s:.3f} s; oracle tau {tau:.4f}: {stats[0] / 1e6:.1f} M cells "
              f"= {100 * stats[0] / dense:.1f} % of {dense / 1e6:.0f} M, {oracle_s:.3f} CPU s; search {search_s:.3f} s "
              f"(CPU {search_cpu:.3f} s), {run.cells / 1e6:.1f} M cells; 2 threads {threads_s:.3f} s; hits {same}",
              flush=True)
        if args.rows:
            n, blocks = len(q), sum(-(-m // 8) for m in prepared.lengths)
            computed, alive = stats[PROFILE_SLOTS:PROFILE_SLOTS + n], stats[PROFILE_SLOTS + n:PROFILE_SLOTS + 2 * n]
            edges = np.linspace(0, n, 11).round().astype(int)
            print("    rows       " + " ".join(f"{a:>3}-{b - 1:<3}" for a, b in zip(edges[:-1], edges[1:])))
            print("    computed % " + " ".join(f"{100 * computed[a:b].mean() / blocks:7.1f}"
                                               for a, b in zip(edges[:-1], edges[1:])))
            print("    alive %    " + " ".join(f"{100 * alive[a:b].mean() / blocks:7.1f}"
                                               for a, b in zip(edges[:-1], edges[1:])))
    print(f"worst search {worst:.3f} s per query at {total / archive.rate / 3600:.1f} h, 1 process on 2 threads "
          f"(bar at 100 h: 1.5 s on 2 cores); {load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
