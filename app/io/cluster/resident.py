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
shard scans its documents in groups (:func:`app.core.dtw.excerpt.search.find_excerpts`
per group, with the current threshold; the groups most like the query first)
while a thread publishes the costs of its current picks and reads the other
shards' picks through one dask ``Variable`` per shard.  Every such pick is a pick of the single-process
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
from app.core.dtw.excerpt.search import ExcerptDocuments, find_excerpts, merge_excerpts
from app.io.cluster.tau_exchange import SharedTau

#: Frames per group of the excerpt scan: the threshold is exchanged between groups.
GROUP_FRAMES = 20_000


@dataclass(frozen=True)
class ShardSpec:
    """Shard ``shard`` of ``shards`` of ``feature_set`` in the library ``folder`` at ``generation``
    (its documents: :func:`shard_documents`).

    ``group_frames``: frames per group of the excerpt scan (the threshold is exchanged between groups).
    """

    folder: str
    generation: int
    feature_set: str
    shard: int
    shards: int
    group_frames: int = GROUP_FRAMES

    @property
    def key(self) -> tuple:
        return self.folder, self.feature_set, self.shard, self.shards, self.group_frames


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
        self.open_seconds = time.perf_counter() - started

    @cached_property
    def excerpt_groups(self) -> list[tuple[list[int], ExcerptDocuments]]:
        """``(document ids, ExcerptDocuments)`` per group of about ``spec.group_frames`` frames."""
        groups, ids, docs, frames = [], [], [], 0
        for offset, (doc_id, seq) in enumerate(zip(self.ids, self.sequences)):
            ids.append(int(doc_id))
            docs.append(seq)
            frames += len(seq)
            if frames >= self.spec.group_frames or offset == len(self.sequences) - 1:
                groups.append((ids, ExcerptDocuments(docs)))
                ids, docs, frames = [], [], 0
        return groups

    @cached_property
    def prefix_sums(self) -> list[list[np.ndarray]]:
        """Per group, per document, the float64 running sums of its frames at every 8th frame
        ((m // 8 + 1, d), for :meth:`group_order`)."""
        out, position = [], 0
        for ids, _ in self.excerpt_groups:
            sums = []
            for seq in self.sequences[position:position + len(ids)]:
                running = np.concatenate([np.zeros((1, seq.shape[1])), np.cumsum(seq, axis=0, dtype=np.float64)])
                sums.append(running[::8].copy())
            out.append(sums)
            position += len(ids)
        return out

    def group_order(self, query: np.ndarray) -> np.ndarray:
        """Groups in the order to scan them for ``query``: the group whose documents hold the window of the
        query's length with the mean frame nearest the query's mean frame first.

        A heuristic only (any order gives the same hits): the threshold falls fastest when the best
        matches are scanned first, and with the final threshold known a scan computes ~5 % of the cells
        it computes from none (10 h archive, measured).
        """
        blocks, mean = max(1, len(query) // 8), query.mean(axis=0)
        scores = []
        for sums in self.prefix_sums:
            best = np.inf
            for c in sums:  # windows of the query's length starting every 8th frame
                if len(c) > blocks:
                    best = min(best, float((((c[blocks:] - c[:-blocks]) / (8 * blocks) - mean) ** 2).sum(1).min()))
            scores.append(best)
        return np.argsort(scores, kind="stable")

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
        """Build the layout of ``kind`` ("excerpts" or "ranking") now; returns the seconds it took."""
        started = time.perf_counter()
        _ = self.prefix_sums if kind == "excerpts" else self.dtw_library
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
                          shards: int = 1, rule: ExcerptRule = ExcerptRule(), stop: str | None = None) -> dict:
    """Task: the k best excerpts of the shard's documents (global document ids), sharing tau on ``channel``.

    ``stop``: the name of a dask ``Event`` the client sets to cancel the query; checked before each group
    (the result is then incomplete, ``"stopped": True``, and the client merges nothing).
    """
    started = time.perf_counter()
    held, resident = resident_shard(spec)
    exchange = SharedTau(channel, shard, shards, k)
    hits, tau, cells, stopped = [], np.inf, 0, False
    groups = held.excerpt_groups
    cancelled = _stop_event(stop)
    try:
        for index in held.group_order(query):
            if cancelled is not None and cancelled.is_set():
                stopped = True
                break
            ids, documents = groups[index]
            found, stats = find_excerpts(query, documents, k, tau=tau, document_ids=ids, rule=rule)
            hits = merge_excerpts([hits, found], k)
            cells += stats.cells
            tau = min(tau, stats.tau)
            if len(hits) == k:  # the shard's own picks so far (true picks): their k-th bounds the global k-th
                tau = min(tau, hits[-1].cost)
            tau = exchange.bound([h.cost for h in hits], tau)
    finally:
        exchange.close()
    return {"hits": hits, "cells": cells, "resident": resident, "seconds": time.perf_counter() - started,
            "tau": tau, "pid": os.getpid(), "worker": _here(), "stopped": stopped}


def _stop_event(name: str | None):
    """The dask ``Event`` ``name`` as seen from this task (None without a name)."""
    if name is None:
        return None
    from distributed import Event, get_client

    return Event(name, client=get_client())


def rank_shard(spec: ShardSpec, query, k: int, band, normalization: str, strategy: str) -> dict:
    """Task: the k nearest documents of the shard (global indices) by :func:`app.core.retrieval.ranking.rank`."""
    from app.core.retrieval.ranking import rank

    held, resident = resident_shard(spec)
    result = rank(query, held.dtw_library, k, band=band, normalization=normalization, strategy=strategy)
    return {"indices": held.ranked_ids[np.asarray(result.indices)], "distances": np.asarray(result.distances),
            "stats": result.stats, "resident": resident, "pid": os.getpid(),
            "worker": _here()}
