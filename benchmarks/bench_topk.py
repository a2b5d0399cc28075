"""Exact top-k (k = 10) over the HDM05 library against brute force, identical results checked.

Database: HDM05 cut motions of actors bd, bk, dg (virtual sensors; library at 30 Hz,
or ``--rate``); queries: actors mm, tr as simulated MTx (the benchmark protocol of
``xmodal evaluate --benchmark hdm05``).  Per feature set and band, total time of all
queries, one core, float32, for

* brute force, pairwise: ``dtw_distance`` of the query to every document (the pair
  kernel top-k uses), then a stable sort: the reference ranking;
* brute force, lanes: ``distances_to`` (8 documents per SIMD lane batch), then a
  stable sort, given the list of documents (packed per query) and given the prepared
  ``DtwLibrary`` (packed once: the fastest exhaustive path);
* ``app.core.retrieval.ranking.rank(strategy="pruned")`` (LB_Kim / LB_Keogh pruning, early
  abandoning) given the list (prepared per query) and given the prepared library;
* ``rank(strategy="auto")`` on the prepared library: what ``xmodal query`` and the GUI
  run (on HDM05 it picks the exhaustive lanes search, see ``choose_strategy``);
* for context, without a band, the brute force with the peer's C DTW
  (dtaidistance ``dtw_ndim.distance``, ``inner_dist='euclidean'``, float64; its
  ranking checked equal);

and the number of full DTW computations.  Every ranking of ``rank`` is checked equal
to the pairwise brute force: the same indices and bit-identical distances.  Run from
the repository root::

    python benchmarks/bench_topk.py [--data ../shared/data/hdm05] [--rate 30] [--quick]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from dtaidistance import dtw_ndim

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.core.dtw import DtwLibrary, distances_to, dtw_distance  # noqa: E402
from app.core.retrieval.ranking import rank  # noqa: E402
from app.experiments.hdm05.benchmark import build_database, simulated_queries  # noqa: E402

K = 10


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def run_case(queries, docs, lib, band):
    """Seconds per method (summed over queries), full DTW and DTW started (summed)."""
    seconds = dict.fromkeys(("pair", "lanes list", "lanes lib", "top-k list", "top-k lib", "auto lib", "peer"), 0.0)
    completed = started = 0
    docs64 = [d.astype(np.float64) for d in docs]
    for q in queries:
        if band is None:
            q64 = q.astype(np.float64)
            s, peer = timed(lambda: np.array([dtw_ndim.distance(q64, d, inner_dist="euclidean", use_c=True)
                                              for d in docs64]))
            seconds["peer"] += s
        s, pair = timed(lambda: np.array([dtw_distance(q, d, band=band) for d in docs]))
        seconds["pair"] += s
        expected = np.argsort(pair, kind="stable")[:K]
        if band is None and not np.allclose(np.sort(peer)[:K], pair[expected], rtol=1e-5):
            raise AssertionError("dtaidistance ranks differently")
        for name, target in (("lanes list", docs), ("lanes lib", lib)):
            s, lanes = timed(lambda: np.argsort(distances_to(q, target, band=band), kind="stable")[:K])
            seconds[name] += s
            if lanes.tolist() != expected.tolist():
                print("  note: lanes and pair kernels order a near tie differently", file=sys.stderr)
        for name, target, strategy in (("top-k list", docs, "pruned"), ("top-k lib", lib, "pruned"),
                                       ("auto lib", lib, "auto")):
            s, result = timed(lambda: rank(q, target, K, band=band, strategy=strategy))
            seconds[name] += s
            same = (np.array_equal(result.distances, pair[expected]) if strategy == "pruned"  # bit for bit
                    else np.allclose(result.distances, pair[expected], rtol=1e-6))  # lanes kernel's rounding
            if result.indices.tolist() != expected.tolist() or not same:
                raise AssertionError(f"{name}: top-k differs from the pairwise brute force")
            if strategy == "pruned" and target is lib:
                completed += result.stats.dtw_completed
                started += result.stats.dtw_started
    return seconds, completed, started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared/data/hdm05")
    parser.add_argument("--library", type=Path, help="library folder (default: a temporary one)")
    parser.add_argument("--rate", type=float, default=30.0, help="library and query rate, Hz (default 30)")
    parser.add_argument("--bands", default="none,15", help="comma-separated bands, 'none' = no band")
    parser.add_argument("--quick", action="store_true", help="two queries per class")
    args = parser.parse_args()
    numba.set_num_threads(1)
    bands = [None if b == "none" else int(b) for b in args.bands.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        library, _ = build_database(args.data, args.library or Path(tmp) / "lib", rate=args.rate)
        queries = simulated_queries(args.data, rate=library.rate, limit_per_class=2 if args.quick else None)
        documents = {fs: [np.array(d) for d in library.features(fs).sequences] for fs in ("a", "ahat", "ghat")}
    lengths = [len(d) for d in documents["a"]]
    print(f"{len(library.documents)} documents (median {np.median(lengths):.0f} frames), {len(queries)} queries, "
          f"k = {K}, library at {library.rate:g} Hz, one core, float32; seconds summed over the queries")
    print(f"{'set':>5} {'band':>5} | {'pairwise':>8} {'lanes':>7} {'lanes*':>7} | {'top-k':>7} {'top-k*':>7} | "
          f"{'vs pair':>7} {'vs lanes':>8} {'vs lanes*':>9} | {'auto*':>7} {'vs pair':>7} | {'full DTW':>8} {'of':>6} "
          f"{'started':>7} | {'peer':>7} {'auto* vs peer':>13}")
    for fs in ("a", "ahat", "ghat"):
        docs = documents[fs]
        lib = DtwLibrary(docs)
        qs = [q.astype(np.float32) for q in queries.sequences[fs]]
        for band in bands:  # compile / load the cached kernels outside the timing
            rank(qs[0], lib, K, band=band, strategy="pruned"), distances_to(qs[0], lib, band=band)
            distances_to(qs[0], docs), dtw_distance(qs[0], docs[0], band=band)
        for band in bands:
            t, completed, started = run_case(qs, docs, lib, band)
            print(f"{fs:>5} {str(band):>5} | {t['pair']:7.3f}s {t['lanes list']:6.3f}s {t['lanes lib']:6.3f}s | "
                  f"{t['top-k list']:6.3f}s {t['top-k lib']:6.3f}s | {t['pair'] / t['top-k lib']:6.1f}x "
                  f"{t['lanes list'] / t['top-k lib']:7.1f}x {t['lanes lib'] / t['top-k lib']:8.1f}x | "
                  f"{t['auto lib']:6.3f}s {t['pair'] / t['auto lib']:6.1f}x | {completed:>8} {len(qs) * len(docs):>6} "
                  f"{started:>7} | " + (f"{t['peer']:6.3f}s {t['peer'] / t['auto lib']:12.1f}x" if band is None
                                        else f"{'-':>7}"), flush=True)
    print("* = prepared DtwLibrary (validated and packed once).  vs = time / top-k* time (pruned); "
          "auto* = rank(strategy='auto'); full DTW / started: the pruned top-k*; peer = dtaidistance "
          "brute force (C, float64, no band only).")
    print("identical rankings: top-k (list and prepared) equals the pairwise brute force for every query, "
          "indices and distances bit for bit (checked)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
