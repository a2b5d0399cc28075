"""Resident shards, the worker side: each worker opens its part of a library once and keeps it.

A shard is every ``shards``-th document, by length, of one feature set of a
library folder (:class:`ShardSpec`, :func:`shard_documents`).  The worker that first gets a task for it opens
the library's feature store memory-mapped from the folder (a path every worker
can read: one machine, or a shared file system), prepares the documents for the
excerpt search and the whole-document ranking on first use, and keeps them in
a module-level cache of its process, so a later query -- from the same client
or another one -- carries only the query features and the settings.  The cache
is keyed by the library generation: a re-index (a new generation) replaces the
shard instead of searching stale features.

Excerpt search shares its threshold between shards while they run.  Each
shard seeds it from its coarse summaries (:mod:`app.core.dtw.excerpt.seed`), then
scans its documents (:func:`app.core.dtw.excerpt.search.find_excerpts`, the seed's
documents first) while a thread publishes the seed's costs and the costs of its
current picks after every document and reads the other shards' through one dask
``Variable`` per shard.  Every such pick is a pick of the single-process
greedy choice (a pick of cost ``c`` depends only on cheaper candidates of its
own document, and all candidates ``<= tau`` are found), and shards hold
disjoint documents, so the k-th smallest cost of the union of all published
picks is an upper bound of the global k-th cost: lowering ``tau`` to it keeps
every hit of the final merge, which stays exact (:func:`merge_excerpts`).
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import ExcerptDocuments, find_excerpts
from app.io.cluster.stop import Stopped, StopWatch, stop_event
from app.io.cluster.tau_exchange import SharedTau

@dataclass(frozen=True)
class ShardSpec:
    """Shard ``shard`` of ``shards`` of ``feature_set`` in the library ``folder`` at ``generation``
    (its documents: :func:`shard_documents`).

    """

    folder: str
    generation: int
    feature_set: str
    shard: int
    shards: int

    @property
    def key(self) -> tuple:
        return self.folder, self.feature_set, self.shard, self.shards


class Shard:
    """A shard opened on a worker: the memory-mapped sequences, prepared lazily per search kind."""

    def __init__(self, spec: ShardSpec):
        from app.io.library import MotionLibrary

        started = time.perf_counter()
        library = MotionLibrary(spec.folder)
        if library.generation != spec.generation:
            raise ShardStale(f"library {spec.folder} was re-indexed (generation {library.generation}, "
                             f"the query expected {spec.generation}); open it again")
        collection = library.features(spec.feature_set)
        self.spec = spec
        self.ids = shard_documents([len(x) for x in collection.sequences], spec.shard, spec.shards)
        self.sequences = [collection.sequences[i] for i in self.ids]  # views of the mapped store, shortest first
        self.coarse = None if collection.coarse is None else [collection.coarse[i] for i in self.ids]
        self.open_seconds = time.perf_counter() - started

    @cached_property
    def excerpt_documents(self) -> ExcerptDocuments:
        """The shard's documents laid out for the excerpt search, with their coarse summaries (the library's,
        written at index time, or computed now for a library indexed before them)."""
        from app.core.dtw.excerpt.seed import CoarseDocuments

        documents = ExcerptDocuments(self.sequences)
        documents.coarse = CoarseDocuments(documents, means=self.coarse)
        return documents

    @cached_property
    def dtw_library(self):
        """The shard's documents in ascending id (:attr:`ranked_ids`) as a :class:`app.core.dtw.DtwLibrary`
        (float32): the ranking's ties go to the smaller index, as in the single process."""
        from app.core.dtw import DtwLibrary

        return DtwLibrary([self.sequences[i] for i in np.argsort(self.ids)], np.float32)

    @property
    def ranked_ids(self) -> np.ndarray:
        return np.sort(self.ids)

    def prepare(self, kind: str) -> float:
        """Build the layout of ``kind`` ("excerpts" or "ranking") now and run its kernels once on a few frames
        (they load from numba's cache or compile on first use: seconds, which a first query must not pay);
        returns the seconds it took."""
        started = time.perf_counter()
        if kind == "excerpts":
            documents = self.excerpt_documents
            if len(documents):
                probe = np.ascontiguousarray(self.sequences[int(np.argmax(documents.lengths))][:24], np.float64)
                find_excerpts(probe, documents, 1, seed=False, order=[int(np.argmax(documents.lengths))])
                from app.core.dtw.excerpt.seed import seed_tau
                seed_tau(probe, documents, 1)
        else:
            from app.core.retrieval.ranking import rank

            library = self.dtw_library
            if len(self.sequences):
                rank(np.asarray(self.sequences[0]), library, 1)
        return time.perf_counter() - started


def shard_documents(lengths, shard: int, shards: int) -> np.ndarray:
    """Document ids of shard ``shard`` of ``shards``: every ``shards``-th of the documents by ascending length.

    Dealt round-robin in length order, the shards have about equal frames, and each starts with its
    shortest documents: their exact picks are cheap and give the first finite threshold, before the long
    documents (a long document scanned with no threshold at all dominated a shard's time).
    """
    return np.argsort(np.asarray(lengths), kind="stable")[shard::shards]


class ShardStale(RuntimeError):
    """The library changed under the shard (re-indexed); the client must open it again."""


_SHARDS: dict[tuple, tuple[int, Shard]] = {}
_LOCK = threading.Lock()


def tune_allocator() -> bool:
    """Undo the dask nanny's ``MALLOC_TRIM_THRESHOLD_=65536`` in this process (glibc ``mallopt``).

    With it every large temporary of the scan (candidate buffers of ~0.5 MB per document) is a fresh
    ``mmap`` and page faults: the same shard search ran 4x slower in a nanny's worker than in a plain
    process (0.62 s against 0.16 s, measured).  A worker that keeps a shard resident keeps its heap too:
    trimming above 256 MiB, ``mmap`` only from 32 MiB.  Returns whether glibc took it.
    """
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(-1, 256 << 20)) and bool(libc.mallopt(-3, 32 << 20))  # M_TRIM_, M_MMAP_THRESHOLD
    except (OSError, AttributeError):  # not glibc: its allocator was never told otherwise
        return False


def resident_shard(spec: ShardSpec) -> tuple[Shard, bool]:
    """The worker's shard for ``spec``, opened now if it is not resident; ``(shard, was_resident)``."""
    with _LOCK:
        held = _SHARDS.get(spec.key)
        if held is not None and held[0] == spec.generation:
            return held[1], True
        for key in [k for k, (gen, _) in _SHARDS.items() if k[0] == spec.folder and gen != spec.generation]:
            del _SHARDS[key]  # an older generation of this library: its features are stale
        if not _SHARDS:
            tune_allocator()
        shard = Shard(spec)
        _SHARDS[spec.key] = (spec.generation, shard)
        return shard, False


def load_shard(spec: ShardSpec, kinds=("excerpts",)) -> dict:
    """Task: make ``spec`` resident here with the layouts ``kinds``; what it cost and weighs."""
    shard, resident = resident_shard(spec)
    seconds = {kind: shard.prepare(kind) for kind in kinds}
    return {"pid": os.getpid(), "resident": resident, "open_s": shard.open_seconds, "prepare_s": seconds,
            "rss_bytes": resident_memory(), "worker": _here()}


def drop_shards() -> int:
    """Task: forget every resident shard of this worker (benchmarks: measure a cold load); how many."""
    with _LOCK:
        count = len(_SHARDS)
        _SHARDS.clear()
    return count


def _worker_threads() -> None:
    """numba's parallel kernels on as many threads as the dask worker has (``--nthreads``), not on every core:
    two single-thread workers on two cores each ran two numba threads, four on two cores."""
    try:
        from distributed import get_worker

        threads = int(get_worker().state.nthreads)
    except (ValueError, AttributeError):
        return
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def _here() -> str | None:
    """The address of the worker running this task (None outside a worker)."""
    try:
        from distributed import get_worker
        return get_worker().address
    except ValueError:
        return None


def resident_memory() -> int:
    """This process's resident set size in bytes (Linux /proc; 0 where it is not readable)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def search_excerpts_shard(spec: ShardSpec, query, k: int, channel: str | None = None, shard: int = 0,
                          shards: int = 1, rule: ExcerptRule = ExcerptRule(), query_id: str = "",
                          stop: str | None = None) -> dict:
    """Task: the k best excerpts of the shard's documents (global document ids), sharing tau on ``channel``.

    The shard seeds its threshold from its coarse summaries (:func:`app.core.dtw.excerpt.seed.seed_tau`)
    and publishes the seed's costs beside its picks, so every shard starts from the best seed of all.
    ``stop``: the name of a dask ``Event`` the client sets to cancel the query; looked at between documents
    (at most every :data:`app.io.cluster.stop.POLL_S`: each look is a round trip to the scheduler); the result is then
    incomplete, ``"stopped": True``, and the client merges nothing.
    """
    from app.core.dtw.excerpt.seed import scan_order, seeded_start

    started = time.perf_counter()
    held, resident = resident_shard(spec)
    query = np.ascontiguousarray(query, dtype=np.float64)
    documents = held.excerpt_documents
    exchange = SharedTau(channel, shard, shards, k, query_id)
    watch = StopWatch(stop_event(stop))
    hits, stats, seeded = [], None, 0.0
    try:
        if watch.stopped():
            raise Stopped
        tau, costs, first = seeded_start(query, documents, k, rule)
        exchange.seeds(costs)
        seeded = time.perf_counter() - started
        order = scan_order(first, len(documents))

        def bound(picks, tau_now):
            if watch.stopped():
                raise Stopped
            return exchange.bound(picks, tau_now)

        hits, stats = find_excerpts(query, documents, k, tau=exchange.bound([], tau), document_ids=held.ids,
                                    rule=rule, seed=False, exchange=bound, order=order)
    except Stopped:
        pass
    finally:
        exchange.close()
    return {"hits": hits, "cells": stats.cells if stats else 0, "resident": resident,
            "seconds": time.perf_counter() - started, "seed_s": seeded, "tau": stats.tau if stats else np.inf,
            "pid": os.getpid(), "worker": _here(), "stopped": stats is None}




def rank_shard(spec: ShardSpec, query, k: int, band, normalization: str, strategy: str) -> dict:
    """Task: the k nearest documents of the shard (global indices) by :func:`app.core.retrieval.ranking.rank`."""
    from app.core.retrieval.ranking import rank

    held, resident = resident_shard(spec)
    _worker_threads()
    result = rank(query, held.dtw_library, k, band=band, normalization=normalization, strategy=strategy)
    return {"indices": held.ranked_ids[np.asarray(result.indices)], "distances": np.asarray(result.distances),
            "stats": result.stats, "resident": resident, "pid": os.getpid(),
            "worker": _here()}
