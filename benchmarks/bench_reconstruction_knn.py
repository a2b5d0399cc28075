"""Nearest-neighbour search for the reconstruction: scipy's cKDTree against approximate indexes.

The live reconstruction searches the knowledge base once per device frame
(100 Hz); the issue's limit is a median of 2 ms per search on 10^6 frames.

Data: the search vectors of the HDM05 cut motions (five units, orientation +
acceleration, the default window and weights, projected onto the default
principal axes, exactly what :class:`app.core.reconstruction.NeighbourIndex`
searches), knowledge base = actors bd, bk, dg, mm.  **Scale-up** to 10^5 and
10^6 frames (HDM05 has 59,097 at 100 Hz): copies of every knowledge-base
motion played at a random tempo (uniform 0.8-1.25, linear interpolation of its
vector sequence) plus Gaussian noise of 10 % of each axis' spread, until the
size is reached.  Queries: 500 frames of actor tr's simulated MTx units
(the evaluation's realistic errors when its cache exists, else tr's virtual
sensors), one at a time as live.

Printed per size and method: build time, median / p90 query time (single
thread), recall@K against the exact search (cKDTree is exact).  Run::

    PYTHONPATH=$PWD XMODAL_CACHE=/tmp/xmcache python benchmarks/bench_reconstruction_knn.py \\
        --data ../shared/data/hdm05 [--sizes 100000 1000000] [--k 32]

hnswlib and faiss-cpu are measured when installed (``pip install hnswlib faiss-cpu``).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np


def scaled_up(points: np.ndarray, motion: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    """``points`` plus tempo-warped, noisy copies of its motions until ``size`` rows (see the docstring)."""
    spread = points.std(axis=0)
    parts, total = [points], len(points)
    bounds = np.flatnonzero(np.diff(np.concatenate([[-1], motion, [-2]])) != 0)
    while total < size:
        for a, b in zip(bounds[:-1], bounds[1:]):
            seq = points[a:b]
            rate = rng.uniform(0.8, 1.25)
            t = np.arange(0, len(seq) - 1, rate)
            lo = np.floor(t).astype(int)
            hi = np.minimum(lo + 1, len(seq) - 1)
            w = (t - lo)[:, None]
            copy = (1 - w) * seq[lo] + w * seq[hi] + rng.normal(size=(len(t), seq.shape[1])) * 0.1 * spread
            parts.append(copy)
            total += len(copy)
            if total >= size:
                break
    return np.ascontiguousarray(np.vstack(parts)[:size])


def timed_queries(search, queries) -> np.ndarray:
    times = []
    for q in queries:
        start = time.perf_counter()
        search(q)
        times.append(time.perf_counter() - start)
    return np.array(times) * 1000


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data/hdm05"))
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--k", type=int, default=32)
    parser.add_argument("--queries", type=int, default=500)
    parser.add_argument("--kdtree-queries", type=int, default=200, help="fewer for the slow exact search")
    args = parser.parse_args()

    from scipy.spatial import cKDTree

    from app.core.reconstruction import ReconstructionSettings
    from app.core.reconstruction.index import Projection
    from app.io.reconstruction_store import cached_knowledge_base
    from app.paths import cache_dir

    paths = sorted((args.data / "cut_amc").rglob("HDM_*_*_*_120.amc"))
    kb = cached_knowledge_base(paths, cache_dir(), 100.0)
    actors = np.array(kb.motion_actors)[kb.motion]
    train, test = kb.subset(np.flatnonzero(actors != "tr")), kb.subset(np.flatnonzero(actors == "tr"))
    settings = ReconstructionSettings()
    scaling = settings.scaling(train)
    vectors = train.vectors(settings.sensors, scaling)
    project = Projection(vectors, settings.dims)
    base = project(vectors)
    rng = np.random.default_rng(0)
    query_vectors = test.vectors(settings.sensors, scaling)
    queries = project(query_vectors[rng.choice(len(query_vectors), args.queries, replace=False)])
    print(f"search vectors: {vectors.shape[1]} dims projected to {base.shape[1]}; knowledge base {len(base)} "
          f"frames (actors bd bk dg mm); {args.queries} query frames of actor tr; K={args.k}; "
          f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'frames':>9} {'method':<26} {'build s':>8} {'median ms':>10} {'p90 ms':>8} {'recall@K':>9}")
    for size in args.sizes:
        points = scaled_up(base, train.motion, size, rng)
        start = time.perf_counter()
        tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
        build = time.perf_counter() - start
        exact = tree.query(queries, k=args.k)[1]
        ms = timed_queries(lambda q: tree.query(q, k=args.k), queries[: args.kdtree_queries])
        print(f"{size:>9} {'scipy cKDTree (exact)':<26} {build:>8.1f} {np.median(ms):>10.3f} "
              f"{np.percentile(ms, 90):>8.3f} {1.0:>9.3f}", flush=True)
        for name, build_index in _approximate(args.k):
            start = time.perf_counter()
            searches = build_index(points.astype(np.float32))
            build = time.perf_counter() - start
            for ef, search in searches:
                found = [search(q.astype(np.float32)) for q in queries]
                recall = np.mean([len(set(f) & set(e)) / args.k for f, e in zip(found, exact)])
                ms = timed_queries(lambda q: search(q.astype(np.float32)), queries)
                print(f"{size:>9} {name + f' ef={ef}':<26} {build:>8.1f} {np.median(ms):>10.3f} "
                      f"{np.percentile(ms, 90):>8.3f} {recall:>9.3f}", flush=True)
    return 0


def _approximate(k: int):
    """(name, build(points) -> [(ef, search(query) -> rows)]) of the installed approximate indexes."""
    out = []
    try:
        import hnswlib
    except ImportError:
        print("hnswlib not installed: skipped")
    else:
        def build_hnswlib(points):
            index = hnswlib.Index(space="l2", dim=points.shape[1])
            index.init_index(max_elements=len(points), ef_construction=100, M=16)
            index.add_items(points, num_threads=os.cpu_count())
            index.set_num_threads(1)

            def at(ef):
                def search(q):
                    index.set_ef(ef)
                    return index.knn_query(q, k=k)[0][0]
                return search
            return [(ef, at(ef)) for ef in (64, 128, 256)]
        out.append(("hnswlib M=16", build_hnswlib))
    try:
        import faiss
    except ImportError:
        print("faiss-cpu not installed: skipped")
    else:
        def build_faiss(points):
            faiss.omp_set_num_threads(os.cpu_count())
            index = faiss.IndexHNSWFlat(points.shape[1], 16)
            index.hnsw.efConstruction = 100
            index.add(points)
            faiss.omp_set_num_threads(1)

            def at(ef):
                def search(q):
                    index.hnsw.efSearch = ef
                    return index.search(q[None, :], k)[1][0]
                return search
            return [(ef, at(ef)) for ef in (64, 128, 256)]
        out.append(("faiss HNSWFlat M=16", build_faiss))
    return out


if __name__ == "__main__":
    raise SystemExit(main())
