"""How far can exact top-k pruning go on HDM05?  The headroom behind issue 4's 10x target.

An exact search must compute (at least partly) the DTW of every document whose
lower bound does not exceed the final k-th best distance.  This script
measures, on the benchmark of ``bench_topk.py`` (HDM05 bd/bk/dg cut motions as
the database at 30 Hz, mm/tr as simulated-MTx queries, k = 10):

* the concentration of the distances: quantiles of DTW / k-th best;
* for an *ideal* bound with tightness t (bound = t * DTW, computed for free,
  the final k-th best known from the start) the share of documents it cannot
  prune, and the best time that leaves: that share of the prepared lanes brute
  force, against the pairwise brute force and the lanes brute force timed in
  the same run;
* for real bounds, their median tightness and the share they prune given the
  final k-th best: xmodal's bounds (max of LB_Kim, LB_Keogh with the query
  envelope and with the document envelope, as ``dtw.search.topk`` uses them), DTW of
  the features projected on the r leading principal axes of the library (an
  orthogonal projection never lengthens a difference, so a valid bound), and
  DTW of query frames against boxes of s document frames (every fine path maps
  to a coarse path whose cells each hold at least one fine cell; both
  directions), with the cost of each relative to one DTW.

Run from the repository root (about 1 min)::

    python benchmarks/bench_topk_headroom.py [--data ../shared/data/hdm05] [--library DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.core.dtw import DtwLibrary, distance_matrix, distances_to, dtw_distance  # noqa: E402
from app.core.dtw.search import bounds as lb  # noqa: E402
from app.experiments.hdm05.benchmark import build_database, simulated_queries  # noqa: E402

K = 10
TIGHTNESS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@njit(cache=True)
def _dtw_of_costs(cost):
    n, m = cost.shape
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            acc[i + 1, j + 1] = cost[i, j] + min(acc[i, j], acc[i, j + 1], acc[i + 1, j])
    return acc[n, m]


def _boxes(x, s):
    starts = range(0, len(x), s)
    return np.array([x[t:t + s].min(0) for t in starts]), np.array([x[t:t + s].max(0) for t in starts])


def _frames_to_boxes(x, lo, hi):
    gap = np.maximum(lo[None] - x[:, None], 0) + np.maximum(x[:, None] - hi[None], 0)
    return np.sqrt((gap ** 2).sum(-1))


def block_bound(q, c, s):
    """DTW of frames against boxes of ``s`` frames of the other sequence, the larger direction."""
    return max(_dtw_of_costs(_frames_to_boxes(q, *_boxes(c, s))), _dtw_of_costs(_frames_to_boxes(c, *_boxes(q, s))))


def xmodal_bound(q, c, box):
    """The first bound of ``dtw.search.topk.search`` without a band."""
    tmin, tmax, log2 = lb.range_tables(q)
    no_band = np.iinfo(np.int64).max // 4
    column = max(lb.lb_kim(q, c), lb.column_bound(c, tmin, tmax, log2, no_band, no_band))
    rows, tail = np.empty(len(q)), np.zeros(len(q) + 1)
    scratch = np.empty((4, len(c), q.shape[1]))
    return max(column, lb.document_row_bounds(q, c, box, no_band, no_band, -1, scratch, rows, tail))


def timed(fn, queries):
    start = time.perf_counter()
    for q in queries:
        fn(q)
    return time.perf_counter() - start


def report(name, bounds, dtw, kth):
    assert np.all(bounds <= dtw * (1 + 1e-9) + 1e-9), f"{name} is not a lower bound"
    pruned = np.mean(bounds > kth)
    print(f"    {name:<34} tightness {np.median(bounds / dtw):.2f}, prunes {pruned:5.1%} "
          f"-> at best {1 / max(1 - pruned, 1e-9):.1f}x the lanes brute force if free")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared/data/hdm05")
    parser.add_argument("--library", type=Path, help="library folder (default: a temporary one)")
    parser.add_argument("--sample", type=int, default=30, help="queries used for the block bounds (slow, Python)")
    args = parser.parse_args()
    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        library, _ = build_database(args.data, args.library or Path(tmp) / "lib")
        queries = simulated_queries(args.data, rate=library.rate)
        documents = {fs: [np.array(d, dtype=np.float64) for d in library.features(fs).sequences]
                     for fs in ("a", "ahat", "ghat")}
    print(f"{len(documents['a'])} documents, {len(queries.sequences['a'])} queries, k = {K}, one core")
    rng = np.random.default_rng(0)
    for fs, docs in documents.items():
        qs = [np.array(q, dtype=np.float64) for q in queries.sequences[fs]]
        docs32, qs32 = [d.astype(np.float32) for d in docs], [q.astype(np.float32) for q in qs]
        lib = DtwLibrary(docs32)
        distances_to(qs32[0], lib), dtw_distance(qs32[0], docs32[0])  # compiled / cached outside the timing
        t_pair = timed(lambda q: [dtw_distance(q, d) for d in docs32], qs32)
        t_lanes = timed(lambda q: distances_to(q, lib), qs32)
        dtw = distance_matrix(qs, docs)
        kth = np.sort(dtw, axis=1)[:, K - 1:K]
        print(f"\n{fs} (d = {docs[0].shape[1]}): brute force pairwise {t_pair:.3f} s, lanes* {t_lanes:.3f} s "
              f"({t_pair / t_lanes:.1f}x) for all queries")
        print("  DTW / k-th best, quantiles 10/25/50/75/90 %:",
              " ".join(f"{v:.2f}" for v in np.quantile(dtw / kth, [0.1, 0.25, 0.5, 0.75, 0.9])))
        print("  ideal bound of tightness t: share left to align, best time vs pairwise / vs lanes*")
        for t in TIGHTNESS:
            left = max(np.mean(dtw * t <= kth), K / dtw.shape[1])
            print(f"    t = {t:.1f}: {left:5.1%} left -> at best {t_pair / (left * t_lanes):5.1f}x pairwise, "
                  f"{1 / left:4.1f}x lanes*")
        print("  real bounds (given the final k-th best):")
        boxes = np.stack([np.stack([d.min(0), d.max(0)]) for d in docs])
        used = np.array([[xmodal_bound(q, d, boxes[j]) for j, d in enumerate(docs)] for q in qs])
        report("xmodal (LB_Kim, LB_Keogh both ways)", used, dtw, kth)
        axes = np.linalg.svd(np.concatenate(docs) - np.concatenate(docs).mean(0), full_matrices=False)[2]
        for r in (2, 4, 6):
            proj = distance_matrix([q @ axes[:r].T for q in qs], [d @ axes[:r].T for d in docs])
            report(f"DTW on {r} principal axes (cost ~{(r + 3) / (docs[0].shape[1] + 3):.2f} DTW)", proj, dtw, kth)
        pick = rng.choice(len(qs), min(args.sample, len(qs)), replace=False)
        for s in (2, 4):
            blocks = np.array([[block_bound(qs[i], d, s) for d in docs] for i in pick])
            report(f"frames vs boxes of {s} (cost ~{2 / s:.2f} DTW)", blocks, dtw[pick], kth[pick])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
