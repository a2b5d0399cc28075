"""Excerpt search on a >= 10 h archive: brute-force subsequence DTW vs the pruned search, same run, same hits.

    python benchmarks/bench_excerpts.py [--hours 10] [--queries 6] [--k 10] [--rounds 3] [--distributed]
                                        [--tempo 3] [--cost per-frame]

The archive (``app.io.library.archive``) is built from ../shared/data on the
first run and cached (``$XMODAL_CACHE/archive`` or ``~/.cache/xmodal/archive``).
Queries are held out: 3-5 s windows of a demo-performer take with a seed that
is not in the archive, and tempo-varied windows of the HDM05 bd take (whose
unvaried copy is an archive document).  Per query and round, brute force
(:func:`app.core.dtw.excerpt.search.brute_force_excerpts`, the full DP with
SIMD block kernel) and pruned (:func:`~app.core.dtw.excerpt.search.find_excerpts`)
run back to back on one core over the same prepared documents
(:class:`~app.core.dtw.excerpt.search.ExcerptDocuments`, built once, its time printed);
the hits must be identical.  Printed: medians
and spread over rounds of wall time and of process CPU time (on a shared
machine the CPU time is what one core spent), the ratios, the share of cells
computed, and ``uptime`` load before and after.  ``--distributed`` also searches the archive sharded on
a dask LocalCluster and checks the hits against the single-process ones.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.core.dtw.excerpt.rule import COSTS, TEMPOS, ExcerptRule  # noqa: E402
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts  # noqa: E402
from app.io.library.archive import _varied, build_archive  # noqa: E402


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def queries(data: Path, count: int, rate: float, seed: int = 7):
    from app.core.demo.generate import generate_demo
    from app.core.features.pipeline import retrieval_features
    from app.io.library.extract import file_features

    rng = np.random.default_rng(seed)
    take = generate_demo(seed)
    seq, _ = retrieval_features(take.inertial, "a", rate)
    out = []
    for segment in take.segments:
        length = int(rng.uniform(3, 5) * rate)
        a = int(segment.start_s * rate)
        if a + length <= len(seq):
            out.append((f"demo seed {seed} {segment.label} {a / rate:.1f} s + {length / rate:.1f} s",
                        seq[a:a + length].astype(np.float64)))
    bd = file_features(data / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d", ("a",), rate).sequences["a"]
    for a in (300, 900):
        out.append((f"HDM05 bd take {a / rate:.0f} s, tempo varied", _varied(bd[a:a + int(4 * rate)], rng)))
    picks = np.linspace(0, len(out) - 1, min(count, len(out))).round().astype(int)
    return [out[i] for i in picks]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "data")
    parser.add_argument("--hours", type=float, default=10.0)
    parser.add_argument("--queries", type=int, default=6)
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--distributed", action="store_true")
    parser.add_argument("--tempo", type=int, choices=TEMPOS, default=3, help="the rule's largest speed ratio")
    parser.add_argument("--cost", choices=COSTS, default="per-frame", help="the rule's cost")
    args = parser.parse_args()
    rule = ExcerptRule(args.tempo, args.cost)
    cache = Path(os.environ.get("XMODAL_CACHE", Path.home() / ".cache" / "xmodal")) / "archive"
    start = time.perf_counter()
    archive = build_archive(args.data, hours=args.hours, cache=cache)
    docs = [np.asarray(d, dtype=np.float64) for d in archive.documents]
    frames = sum(len(d) for d in docs)
    print(f"archive: {len(docs)} documents, {frames:,} frames = {frames / archive.rate / 3600:.2f} h at "
          f"{archive.rate:g} Hz, d = {docs[0].shape[1]} ({time.perf_counter() - start:.1f} s to build or load)")
    start = time.perf_counter()
    prepared = ExcerptDocuments(docs)
    print(f"documents laid out for the scans once: {time.perf_counter() - start:.2f} s")
    qs = queries(args.data, args.queries, archive.rate)
    find_excerpts(qs[0][1][:20], docs[:1], 2, rule=rule)  # compile outside the timings
    brute_force_excerpts(qs[0][1][:20], docs[:1], 2, rule)
    print(f"{load()}; {args.rounds} rounds, interleaved, one core, k = {args.k}; {rule.describe()}")
    times = {name: ([], []) for name, _ in qs}
    cpu = {name: ([], []) for name, _ in qs}  # process CPU time: what one core spent, whatever the neighbours do
    fractions = {}
    cpu_known = {}  # pruned with the final k-th cost given from the start: the ceiling of these bounds
    for r in range(args.rounds):
        for name, q in qs:
            t0, c0 = time.perf_counter(), time.process_time()
            want = brute_force_excerpts(q, prepared, args.k, rule)
            t1, c1 = time.perf_counter(), time.process_time()
            got, stats = find_excerpts(q, prepared, args.k, rule=rule)
            t2, c2 = time.perf_counter(), time.process_time()
            if got != want:
                print(f"MISMATCH for {name}: {got} vs {want}")
                return 1
            t3 = time.process_time()
            known, _ = find_excerpts(q, prepared, args.k, tau=want[-1].cost if want else np.inf, rule=rule)
            cpu_known.setdefault(name, []).append(time.process_time() - t3)
            if known != want:
                print(f"MISMATCH with the k-th cost known for {name}")
                return 1
            times[name][0].append(t1 - t0)
            times[name][1].append(t2 - t1)
            cpu[name][0].append(c1 - c0)
            cpu[name][1].append(c2 - c1)
            fractions[name] = stats.cell_fraction
    print(f"{'query':<52} {'frames':>6} {'brute s':>8} {'pruned s':>9} {'spread':>13} {'ratio':>6} "
          f"{'cpu brute':>9} {'cpu pruned':>10} {'cpu ratio':>9} {'cells':>6}")
    ratios, pruned_all, cpu_ratios, cpu_all, brute_all = [], [], [], [], []
    for name, q in qs:
        brute, pruned = (np.median(x) for x in times[name])
        brute_cpu, pruned_cpu = (np.median(x) for x in cpu[name])
        ratios.append(brute / pruned)
        cpu_ratios.append(brute_cpu / pruned_cpu)
        pruned_all.extend(times[name][1])
        brute_all.extend(times[name][0])
        cpu_all.extend(cpu[name][1])
        print(f"{name:<52} {len(q):>6} {brute:>8.3f} {pruned:>9.3f} "
              f"{min(times[name][1]):>6.3f}-{max(times[name][1]):<6.3f} {brute / pruned:>5.1f}x "
              f"{brute_cpu:>9.3f} {pruned_cpu:>10.3f} {brute_cpu / pruned_cpu:>8.1f}x {100 * fractions[name]:>5.1f}%")
    print(f"wall: median ratio {np.median(ratios):.1f}x (min {min(ratios):.1f}x); pruned median "
          f"{np.median(pruned_all):.3f} s, max {max(pruned_all):.3f} s per query; hits identical; {load()}")
    ceiling = [np.median(cpu[name][0]) / np.median(cpu_known[name]) for name, _ in qs]
    print("cpu with the k-th cost known in advance (what these bounds allow at best): "
          + ", ".join(f"{r:.1f}x" for r in ceiling) + f"; median {np.median(ceiling):.1f}x")
    print(f"brute force: median {np.median(brute_all):.3f} s, max {max(brute_all):.3f} s per query")
    print(f"cpu:  median ratio {np.median(cpu_ratios):.1f}x (min {min(cpu_ratios):.1f}x); pruned median "
          f"{np.median(cpu_all):.3f} s, max {max(cpu_all):.3f} s CPU per query")
    if args.distributed:
        from app.io.cluster.ranking import dask_client
        from app.io.cluster.excerpts import distributed_excerpts
        with dask_client() as client:
            for name, q in qs:
                t0 = time.perf_counter()
                hits = distributed_excerpts(client, q, docs, args.k, rule=rule)
                same = hits == find_excerpts(q, prepared, args.k, rule=rule)[0]
                print(f"dask LocalCluster {name}: {time.perf_counter() - t0:.2f} s, hits "
                      f"{'identical' if same else 'DIFFERENT'}")
                if not same:
                    return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
