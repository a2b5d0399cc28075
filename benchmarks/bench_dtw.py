"""DTW engine benchmark: Mcells/s against dtaidistance (C) and tslearn on identical inputs.

Run from the repository root::

    python benchmarks/bench_dtw.py            # default, about 3 minutes on 2 cores
    python benchmarks/bench_dtw.py --quick    # smaller cases, no cold-compile run

Timings are medians of interleaved rounds (the machine is shared and noisy);
ratios compare runs made in the same round.  ``cells`` = n * m per pair.
Every result is checked against dtaidistance's ``inner_dist='euclidean'``
(our definition); tslearn computes sqrt of the squared-cost DTW, so it is
checked against dtaidistance's default squared inner distance instead.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from dtaidistance import dtw_ndim
from tslearn.metrics import cdist_dtw
from tslearn.metrics import dtw as tslearn_dtw

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.core.dtw import distance_matrix, distances_to, dtw_distance, top_k  # noqa: E402

D = 10

#: The clock of every timing: wall time (default), or with ``--clock cpu`` the process's CPU time (all
#: its threads), which a loaded shared machine disturbs much less for the one-core cases.
CLOCK = time.perf_counter


def timed(fn):
    start = CLOCK()
    out = fn()
    return CLOCK() - start, out


def rounds(cases: dict, n_rounds: int) -> dict:
    """Run every case once per round, interleaved; return median seconds, the last result, all seconds."""
    times = {name: [] for name in cases}
    results = {}
    if n_rounds > 1:
        for fn in cases.values():  # untimed: loading kernels from numba's cache would land in round one
            fn()
    for _ in range(n_rounds):
        for name, fn in cases.items():
            seconds, results[name] = timed(fn)
            times[name].append(seconds)
    return {name: (statistics.median(t), results[name], t) for name, t in times.items()}


def dtai(q, c, squared=False):
    return dtw_ndim.distance(q, c, inner_dist="squared euclidean" if squared else "euclidean", use_c=True)


def report(title, cells, timings, base="dtaidistance C"):
    print(f"\n{title}  ({cells / 1e6:.1f} Mcells)")
    ref_times = timings[base][2]
    for name, (seconds, _, times) in timings.items():
        # the ratio of each round (both timed in that round), so the spread shows the machine's noise
        ratios = [r / t for r, t in zip(ref_times, times)]
        print(f"  {name:34s} {seconds * 1e3:9.1f} ms {cells / seconds / 1e6:8.0f} Mcells/s  "
              f"x{statistics.median(ratios):5.2f} vs {base} (rounds {min(ratios):.2f}-{max(ratios):.2f})")


def check(got, want, rtol, what):
    np.testing.assert_allclose(got, want, rtol=rtol, err_msg=what)


def one_query_many(rng, n_docs, n_rounds):
    q = rng.normal(size=(500, D)).cumsum(0)
    docs = [rng.normal(size=(int(m), D)).cumsum(0) for m in rng.integers(500, 1500, n_docs)]
    cells = sum(len(q) * len(c) for c in docs)
    q32, docs32 = q.astype(np.float32), [c.astype(np.float32) for c in docs]
    want = np.array([dtai(q, c) for c in docs])

    def ours(threads, qq, dd):
        def run():
            numba.set_num_threads(threads)
            return distances_to(qq, dd)
        return run

    timings = rounds({
        "dtaidistance C": lambda: np.array([dtai(q, c) for c in docs]),
        "tslearn (squared cost)": lambda: cdist_dtw([q], docs)[0],
        "xmodal f64, 1 core": ours(1, q, docs),
        "xmodal f32, 1 core": ours(1, q32, docs32),
        "xmodal f64, 2 cores": ours(2, q, docs),
        "xmodal f32, 2 cores": ours(2, q32, docs32),
    }, n_rounds)
    for name, (_, got, _) in timings.items():
        if name.startswith("xmodal"):
            check(got, want, 1e-12 if "f64" in name else 1e-4, name)
    check(timings["tslearn (squared cost)"][1], [dtai(q, c, squared=True) for c in docs], 1e-9, "tslearn")
    report(f"one query (500 frames) vs {n_docs} documents (500-1500 frames), d = {D}", cells, timings)


def single_pair(rng, n_rounds):
    q, c = rng.normal(size=(1000, D)).cumsum(0), rng.normal(size=(2000, D)).cumsum(0)
    numba.set_num_threads(1)
    timings = rounds({
        "dtaidistance C": lambda: dtai(q, c),
        "tslearn (squared cost)": lambda: tslearn_dtw(q, c),
        "xmodal f64": lambda: dtw_distance(q, c),
        "xmodal f32": lambda: dtw_distance(q.astype(np.float32), c.astype(np.float32)),
    }, n_rounds)
    check(timings["xmodal f64"][1], timings["dtaidistance C"][1], 1e-12, "pair f64")
    check(timings["xmodal f32"][1], timings["dtaidistance C"][1], 1e-4, "pair f32")
    check(timings["tslearn (squared cost)"][1], dtai(q, c, squared=True), 1e-9, "tslearn")
    report(f"single pair 1000 x 2000 frames, d = {D}, one core", 2e6, timings)


def evaluation_matrix(rng, size, n_rounds):
    queries = [rng.normal(size=(int(n), D)).cumsum(0) for n in rng.integers(100, 1001, size)]
    docs = [rng.normal(size=(int(m), D)).cumsum(0) for m in rng.integers(100, 2001, size)]
    cells = sum(len(q) for q in queries) * sum(len(c) for c in docs)
    q32, d32 = [q.astype(np.float32) for q in queries], [c.astype(np.float32) for c in docs]
    numba.set_num_threads(2)
    distance_matrix(queries[:2], docs[:2])  # compile outside the timings (one round only)
    distance_matrix(q32[:2], d32[:2])
    both = queries + docs
    timings = rounds({
        # dtaidistance computes a full matrix of one list; its block= option restricts it to queries x documents
        "dtaidistance C": lambda: dtw_ndim.distance_matrix(
            both, block=((0, size), (size, 2 * size)), inner_dist="euclidean", use_c=True, parallel=True,
            compact=False)[:size, size:],
        "xmodal f64, 2 cores": lambda: distance_matrix(queries, docs),
        "xmodal f32, 2 cores": lambda: distance_matrix(q32, d32),
    }, n_rounds)
    want = timings["dtaidistance C"][1]
    check(timings["xmodal f64, 2 cores"][1], want, 1e-12, "matrix f64")
    check(timings["xmodal f32, 2 cores"][1], want, 1e-4, "matrix f32")
    report(f"{size} x {size} evaluation matrix (queries 100-1000, documents 100-2000 frames), both cores "
           f"(dtaidistance parallel=True)", cells, timings)


def top_k_search(rng, n_docs):
    # a library of noisy copies of a few prototype motions, like the paper's ten classes
    prototypes = [rng.normal(size=(int(n), D)).cumsum(0) for n in rng.integers(100, 300, 10)]
    docs = []
    for p in prototypes:
        for _ in range(n_docs // 10):
            stretch = np.linspace(0, len(p) - 1, int(len(p) * rng.uniform(0.8, 1.25)))
            warped = np.array([np.interp(stretch, np.arange(len(p)), p[:, k]) for k in range(D)]).T
            docs.append(warped + rng.normal(scale=0.5, size=warped.shape))
    query = docs[3] + rng.normal(scale=0.5, size=docs[3].shape)
    numba.set_num_threads(1)
    top_k(query, docs[:20], 3, band=20)  # compile outside the timings
    print(f"\ntop-k (k = 10) vs brute force, {len(docs)} documents of 80-375 frames, one core")
    for band in (None, 20):
        brute_t, full = timed(lambda: distances_to(query, docs, band=band))
        brute_pair_t, _ = timed(lambda: [dtw_distance(query, c, band=band) for c in docs])
        search_t, (idx, dist, stats) = timed(lambda: top_k(query, docs, 10, band=band))
        assert idx.tolist() == np.argsort(full, kind="stable")[:10].tolist()
        print(f"  band={band}: brute force {len(docs)} full DTW in {brute_t:.2f} s (lanes) / "
              f"{brute_pair_t:.2f} s (pairs); top_k {stats.dtw_completed} full DTW "
              f"({stats.dtw_abandoned} abandoned, {stats.pruned_by_query_envelope + stats.pruned_by_document_envelope}"
              f" pruned) in {search_t:.2f} s -> x{brute_pair_t / search_t:.1f} vs pairs, "
              f"x{brute_t / search_t:.1f} vs lanes; same ranking")


def compile_cost():
    code = ("import time; t = time.perf_counter(); import numpy as np; "
            "from app.core.dtw import dtw_distance, distance_matrix, top_k; "
            "x = np.random.default_rng(0).normal(size=(50, 10)); "
            "dtw_distance(x, x); distance_matrix([x], [x, x]); top_k(x, [x, x], 1, band=3); "
            "print(f'{time.perf_counter() - t:.1f}')")
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        # three starts: in a fresh NUMBA_CACHE_DIR the second start still recompiles, because
        # app.core.dtw.codegen.cache only stamps a cache folder that already held kernels at import
        runs = [subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                               text=True, check=True).stdout.strip() for _ in range(3)]
    print(f"\ncompile cost (import + first calls of pair, matrix and top-k, float64): "
          f"cold cache {runs[0]} s, second start {runs[1]} s, third start {runs[2]} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small cases, skip the cold-compile run")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--only", default="compile,many,pair,matrix,topk",
                        help="comma-separated sections to run (default: all)")
    parser.add_argument("--matrix-rounds", type=int, default=1)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="cpu: process CPU time (summed over threads: for 2-core cases, CPU cost, not latency)")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    only = set(args.only.split(","))
    rng = np.random.default_rng(2024)
    from app.core.dtw.codegen import target
    from app.core.dtw.codegen.simd import LANES
    info = target.describe()
    print(f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} threads available, rounds={args.rounds}, "
          f"{args.clock} clock; "
          f"compiled for {info['cpu']} ({info['vector_bytes'] * 8}-bit vectors, "
          f"{'fma' if info['fused_multiply_add'] else 'no fma'}), {LANES} documents per lane batch; "
          "load average %.2f %.2f %.2f" % os.getloadavg())
    if not args.quick and "compile" in only:
        compile_cost()
    if "many" in only:
        one_query_many(rng, 16 if args.quick else 48, args.rounds)
    if "pair" in only:
        single_pair(rng, args.rounds)
    if "matrix" in only:
        evaluation_matrix(rng, 20 if args.quick else 100, args.matrix_rounds)
    if "topk" in only:
        top_k_search(rng, 500 if args.quick else 2000)
    print("load average %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
