"""Time per query as a synthetic library grows: 10², 10³, 10⁴, 10⁵ documents.

Documents: 20 prototype random walks (d = 10, float32), each copy time-warped and
noised, 20-60 frames by default (``--frames LO HI`` for longer ones).  Queries: a
fresh warped, noised copy of a prototype, of the middle length.  Per library size:
the one-off preparation (``DtwLibrary``), then the median time per query of exact
top-k (``app.core.retrieval.ranking.ranking.rank``, k = 10) on the prepared library, on the plain
list of arrays (prepared per query, up to 10⁴ documents), and of the lanes brute force
on the prepared library (``distances_to`` + sort, on every core), with the top-k
result checked against the brute force, and the median number of full DTWs.

    python benchmarks/bench_library_scale.py [--sizes 100 1000 10000 100000] [--queries 5] [--frames 20 60]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.core.dtw import DtwLibrary, distances_to  # noqa: E402
from app.core.retrieval.ranking import rank  # noqa: E402

D, K, PROTOTYPES = 10, 10, 20


def warped(rng, prototype, length):
    t = np.linspace(0, len(prototype) - 1, length) ** rng.uniform(0.9, 1.1)
    t *= (len(prototype) - 1) / t[-1]
    out = np.stack([np.interp(t, np.arange(len(prototype)), prototype[:, j]) for j in range(D)], axis=1)
    return (out + rng.normal(0, 0.3, size=out.shape)).astype(np.float32)


def library(rng, n, prototypes, frames):
    labels = rng.integers(0, PROTOTYPES, size=n)
    lengths = rng.integers(frames[0], frames[1] + 1, size=n)
    return [warped(rng, prototypes[c], m) for c, m in zip(labels, lengths)]


def median_ms(times):
    return 1000 * statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10_000, 100_000])
    parser.add_argument("--queries", type=int, default=5)
    parser.add_argument("--frames", type=int, nargs=2, default=[20, 60], metavar=("LO", "HI"))
    parser.add_argument("--band", type=int, help="Sakoe-Chiba radius in frames (default: none)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    middle = sum(args.frames) // 2
    prototypes = [np.cumsum(rng.normal(size=(middle, D)), axis=0) for _ in range(PROTOTYPES)]
    queries = [warped(rng, prototypes[rng.integers(PROTOTYPES)], middle) for _ in range(args.queries)]
    warm = DtwLibrary(library(rng, 50, prototypes, args.frames))
    rank(queries[0], warm, K, band=args.band, strategy="pruned"), distances_to(queries[0], warm, band=args.band)  # compile / load
    print(f"d = {D}, k = {K}, documents {args.frames[0]}-{args.frames[1]} frames, queries {middle}, "
          f"band {args.band}, {args.queries} queries per size; top-k one core, brute force on "
          f"{numba.get_num_threads()} threads")
    print(f"{'documents':>10} | {'prepare':>8} | {'top-k*':>9} {'top-k':>9} {'brute*':>9} {'ratio':>6} | "
          f"{'full DTW':>8} | {'top-k* us/doc':>13}")
    for n in args.sizes:
        docs = library(rng, n, prototypes, args.frames)
        start = time.perf_counter()
        lib = DtwLibrary(docs)
        prepare = time.perf_counter() - start
        prepared, plain, brute, full = [], [], [], []
        for q in queries:
            numba.set_num_threads(1)
            t0 = time.perf_counter()
            result = rank(q, lib, K, band=args.band, strategy="pruned")
            t1 = time.perf_counter()
            if n <= 10_000:
                rank(q, docs, K, band=args.band, strategy="pruned")
                plain.append(time.perf_counter() - t1)
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            t2 = time.perf_counter()
            distances = distances_to(q, lib, band=args.band)
            order = np.argsort(distances, kind="stable")[:K]
            brute.append(time.perf_counter() - t2)
            if not np.allclose(result.distances, distances[order], rtol=1e-4):
                raise AssertionError(f"top-k differs from brute force at {n} documents")
            prepared.append(t1 - t0)
            full.append(result.stats.dtw_completed)
        tk, bf = median_ms(prepared), median_ms(brute)
        plain_text = f"{median_ms(plain):7.1f}ms" if plain else f"{'-':>9}"
        print(f"{n:>10} | {prepare:7.2f}s | {tk:7.2f}ms {plain_text} {bf:7.2f}ms {bf / tk:5.1f}x | "
              f"{statistics.median(full):>8.0f} | {1000 * tk / n:13.2f}", flush=True)
        del docs, lib
    print("* = prepared DtwLibrary; ratio = brute* / top-k*")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
