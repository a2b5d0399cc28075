"""Archives past one core: excerpt search over H hours, 1 core against dask workers that keep their shards.

    python benchmarks/bench_archive_scale.py [--hours 10 30] [--queries 6] [--rounds 2] [--k 10] [--workers 2]
                                             [--documents 100000]

The archive is ``app.io.library.archive`` (real HDM05/CMU full takes unchanged, plus 10-minute takes
composed of the HDM05 cut clips and the demo performer's clips, each tempo-warped 0.8-1.25x, scaled
0.9-1.1x and noised, joined by cross-fades), built once for the largest H and cached; a smaller H is its
prefix (the composition is sequential, so the prefix is exactly the smaller build).  It is written once as a
real library folder (catalog + memory-mapped feature store) under ``$XMODAL_CACHE/archive-lib``, which the
workers open themselves.  Queries: those of ``benchmarks/bench_excerpts.py`` (held-out demo windows and
tempo-varied HDM05 windows).

Per H, in one run: on 1 core the brute force (:func:`brute_force_excerpts`) and the pruned search
(:func:`find_excerpts`, seeded from the coarse summaries) over the prepared documents; in one process on
``--workers`` threads (:func:`find_excerpts_threaded`); on a LocalCluster of ``--workers`` single-thread worker
processes the resident shards (:class:`app.io.cluster.shards.ResidentLibrary`): the time to load the shards
once (open + prepare, cold), each worker's resident memory, the per-query median and worst wall time, the
bytes the client sends per query (pickled task arguments) and receives (pickled results); every hit checked
against the brute force in every round; the CPU seconds the process got per wall second (1.0 = a whole core).
Two lines ``archive H h: median X s, worst Y s per query, brute Z s, hits identical``: the resident workers
(the issue's bar at 100 h: median <= 0.5 s, worst <= 1.5 s) and the threads.  ``--documents N``: the whole-document ranking (top-10) of N
synthetic documents (``benchmarks/bench_library_scale.py``'s warped, noised random walks, 20-60 frames,
d = 10), single process against the shards.  The load (``uptime``) is printed before and after.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pickle
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts  # noqa: E402
from app.core.dtw.excerpt.threads import find_excerpts_threaded  # noqa: E402
from app.io.library.archive import build_archive  # noqa: E402


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def write_library(folder: Path, documents, names, rate: float, feature_set: str) -> Path:
    """A library folder holding ``documents`` as ``feature_set`` (once; reused when complete)."""
    from app.io.library.catalog import Catalog, DocumentRecord
    from app.io.library.library import is_library
    from app.io.library.store import write_generation

    # "complete.v2": libraries cached before the catalog recorded store checksums are written again
    if is_library(folder) and (folder / "complete.v2").is_file():
        return folder
    segments, stores = write_generation(folder, 1, [feature_set], [{feature_set: d} for d in documents])
    records = [DocumentRecord(name, hashlib.sha1(name.encode()).hexdigest(), name.split("/")[0], "", "synthetic",
                              rate, len(d), len(d), 0.0) for name, d in zip(names, documents)]
    with Catalog(folder) as catalog:
        catalog.commit_generation(rate, 1, records, segments, {}, [], stores)
    (folder / "complete.v2").touch()
    return folder


def stats(times) -> str:
    return f"median {statistics.median(times):.3f} s, worst {max(times):.3f} s"


def excerpt_scale(args, archive, hours: float, client, cache: Path) -> None:
    from bench_excerpts import queries

    from app.io.cluster.shards import ResidentLibrary
    from app.io.library import MotionLibrary

    docs, names, total = [], [], 0
    for doc, name in zip(archive.documents, archive.names):
        if total >= hours * 3600 * archive.rate:
            break
        docs.append(doc)
        names.append(name)
        total += len(doc)
    folder = write_library(cache / f"archive-{hours:g}h-{len(docs)}", docs, names, archive.rate, "a")
    collection = MotionLibrary(folder).features("a")
    print(f"\narchive {total / archive.rate / 3600:.2f} h: {len(docs)} documents, {total:,} frames, "
          f"{collection.store_rows[0].nbytes / 1e6:.0f} MB of float32 features; {load()}")
    started = time.perf_counter()
    prepared = ExcerptDocuments(collection.sequences)
    _ = prepared.coarse
    print(f"  1 process: documents and coarse summaries prepared in {time.perf_counter() - started:.1f} s")
    qs = queries(args.data, args.queries, archive.rate)
    started = time.perf_counter()
    shards = ResidentLibrary(client, folder, "a")
    loaded = shards.load()
    load_s = time.perf_counter() - started
    print(f"  {len(shards.specs)} resident shards loaded once in {load_s:.1f} s (cold: open + prepare); "
          "worker memory " + ", ".join(f"{r['rss_bytes'] / 1e6:.0f} MB" for r in loaded))
    brute, pruned, threaded, resident, sent, received, identical = [], [], [], [], [], [], True
    cpu_pruned, cpu_threaded = [], []
    for name, q in qs:
        for _ in range(args.rounds):
            t = time.perf_counter()
            want = brute_force_excerpts(q, prepared, args.k)
            brute.append(time.perf_counter() - t)
            t, c = time.perf_counter(), time.process_time()
            alone = find_excerpts(q, prepared, args.k)[0]
            pruned.append(time.perf_counter() - t)
            cpu_pruned.append(time.process_time() - c)
            t, c = time.perf_counter(), time.process_time()
            two = find_excerpts_threaded(q, prepared, args.k, threads=args.workers)[0]
            threaded.append(time.perf_counter() - t)
            cpu_threaded.append(time.process_time() - c)
            t = time.perf_counter()
            spread = shards.excerpts(q, args.k)
            resident.append(time.perf_counter() - t)
            sent.append(shards.payload_bytes)
            received.append(len(pickle.dumps(shards.last, protocol=5)))
            identical &= want == alone == two == spread
        print(f"    {name}: brute {brute[-1]:.3f} s, pruned {pruned[-1]:.3f} s, {args.workers} threads "
              f"{threaded[-1]:.3f} s, resident {resident[-1]:.3f} s (cells per shard "
              + ", ".join(f"{p['cells'] / 1e6:.1f} M" for p in shards.last) + ")", flush=True)
    print(f"  1 core brute force: {stats(brute)}")
    print(f"  1 core pruned:      {stats(pruned)} (CPU {sum(cpu_pruned) / sum(pruned):.2f} s per wall s)")
    print(f"  1 process, {args.workers} threads, pruned, picks shared: {stats(threaded)} "
          f"(CPU {sum(cpu_threaded) / sum(threaded):.2f} s per wall s)")
    print(f"  {len(shards.specs)} dask workers, resident shards, pruned, tau shared: {stats(resident)}")
    print(f"  bytes per query: sent {max(sent):,}, received {max(received):,} "
          f"(features: {collection.store_rows[0].nbytes:,})")
    verdict = 'hits identical' if identical else 'HITS DIFFER'
    hours_label = f"{total / archive.rate / 3600:.1f}"
    print(f"archive {hours_label} h: median {statistics.median(resident):.3f} s, worst {max(resident):.3f} s per "
          f"query, brute {statistics.median(brute):.3f} s, {verdict}  ({len(shards.specs)} resident dask workers; "
          f"bar: median <= 0.5 s, worst <= 1.5 s at 100 h; {load()})")
    print(f"archive {hours_label} h: median {statistics.median(threaded):.3f} s, worst {max(threaded):.3f} s per "
          f"query, brute {statistics.median(brute):.3f} s, {verdict}  (1 process, {args.workers} threads)")
    shards.drop()  # the next H (or the ranking) gets workers holding only its own shards, as a real service would


def ranking_scale(args, client, cache: Path) -> None:
    from bench_library_scale import PROTOTYPES, library, warped

    from app.core.retrieval.ranking import rank
    from app.io.cluster.shards import ResidentLibrary
    from app.io.library import MotionLibrary

    rng = np.random.default_rng(0)
    prototypes = [np.cumsum(rng.normal(size=(40, 10)), axis=0) for _ in range(PROTOTYPES)]
    folder = cache / f"ranking-{args.documents}"
    if not (folder / "complete.v2").is_file():
        docs = library(rng, args.documents, prototypes, (20, 60))
        write_library(folder, docs, [f"walk/{i}" for i in range(len(docs))], 30.0, "ahat")
    collection = MotionLibrary(folder).features("ahat")
    print(f"\nwhole-document ranking, {len(collection):,} documents of 20-60 frames (d = 10); {load()}")
    qrng = np.random.default_rng(1)
    qs = [warped(qrng, prototypes[qrng.integers(PROTOTYPES)], 40) for _ in range(args.queries)]
    started = time.perf_counter()
    lib = collection.dtw_library
    rank(qs[0], lib, 10)
    print(f"  1 core: prepared (and first query) in {time.perf_counter() - started:.1f} s")
    shards = ResidentLibrary(client, folder, "ahat")
    started = time.perf_counter()
    shards.load(("ranking",))
    print(f"  {len(shards.specs)} shards loaded once in {time.perf_counter() - started:.1f} s")
    single, spread, identical = [], [], True
    for q in qs:
        for _ in range(args.rounds):
            t = time.perf_counter()
            a = rank(q, lib, 10)
            single.append(time.perf_counter() - t)
            t = time.perf_counter()
            b = shards.rank(q, 10)
            spread.append(time.perf_counter() - t)
            identical &= a.indices.tolist() == b.indices.tolist() and np.array_equal(a.distances, b.distances)
    print(f"  top-10, 1 process ({rank.__module__}.rank, numba threads): {stats(single)}")
    print(f"  top-10, {len(shards.specs)} dask workers, resident shards: {stats(spread)}; "
          f"{'identical' if identical else 'DIFFER'}  ({load()})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=Path(os.environ.get("XMODAL_SHARED_DATA", "../shared/data")))
    parser.add_argument("--hours", type=float, nargs="*", default=[10.0])
    parser.add_argument("--queries", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--k", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--documents", type=int, default=0, help="also rank N synthetic whole documents")
    args = parser.parse_args()
    from app.io.cluster.ranking import dask_client

    cache = Path(os.environ.get("XMODAL_CACHE", Path.home() / ".cache" / "xmodal"))
    print(f"bench_archive_scale: {os.cpu_count()} cores; {load()}")
    archive = build_archive(args.data, hours=max(args.hours), cache=cache / "archive") if args.hours else None
    with dask_client(workers=args.workers) as client:
        for hours in sorted(args.hours):
            excerpt_scale(args, archive, hours, client, cache / "archive-lib")
        if args.documents:
            ranking_scale(args, client, cache / "archive-lib")
    print(f"\ndone; {load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
