"""Resident shards, the worker side: each worker opens its part of a library once and keeps it.

A shard is a contiguous run of documents of one feature set of a library
folder (:class:`ShardSpec`).  The worker that first gets a task for it opens
the library's feature store memory-mapped from the folder (a path every worker
can read: one machine, or a shared file system), prepares the documents for the
excerpt search and the whole-document ranking on first use, and keeps them in
a module-level cache of its process, so a later query -- from the same client
or another one -- carries only the query features and the settings.  The cache
is keyed by the library generation: a re-index (a new generation) replaces the
shard instead of searching stale features.

Excerpt search shares its threshold between shards while they run.  Each
shard scans its documents in groups (:func:`app.core.dtw.excerpt.search.find_excerpts`
per group, with the current threshold) and, between groups, publishes the
costs of its current picks and reads the other shards' picks through one dask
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

from app.core.dtw.excerpt.search import ExcerptDocuments, find_excerpts, merge_excerpts

#: Frames per group of the excerpt scan: the threshold is exchanged between groups.
GROUP_FRAMES = 200_000


@dataclass(frozen=True)
class ShardSpec:
    """Documents ``start:stop`` of ``feature_set`` in the library ``folder`` at ``generation``.

    ``group_frames``: frames per group of the excerpt scan (the threshold is exchanged between groups).
    """

    folder: str
    generation: int
    feature_set: str
    start: int
    stop: int
    group_frames: int = GROUP_FRAMES

    @property
    def key(self) -> tuple:
        return self.folder, self.feature_set, self.start, self.stop, self.group_frames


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
        if spec.stop > len(collection):
            raise ShardStale(f"library {spec.folder} has {len(collection)} documents with the "
                             f"{spec.feature_set} features, the shard expected {spec.stop}")
        self.spec = spec
        self.sequences = collection.sequences[spec.start:spec.stop]
        self.rows = collection.store_rows
        self.open_seconds = time.perf_counter() - started

    @cached_property
    def excerpt_groups(self) -> list[tuple[list[int], ExcerptDocuments]]:
        """``(document ids, ExcerptDocuments)`` per group of about ``spec.group_frames`` frames."""
        groups, ids, frames = [], [], 0
        for offset, seq in enumerate(self.sequences):
            ids.append(self.spec.start + offset)
            frames += len(seq)
            if frames >= self.spec.group_frames or offset == len(self.sequences) - 1:
                groups.append((ids, ExcerptDocuments([self.sequences[i - self.spec.start] for i in ids])))
                ids, frames = [], 0
        return groups

    @cached_property
    def dtw_library(self):
        """The shard's documents as a :class:`app.core.dtw.DtwLibrary` (float32; over the mapped rows when adjacent)."""
        from app.core.dtw import DtwLibrary

        if self.rows is not None:
            flat, offsets = self.rows
            return DtwLibrary.from_flat(flat, offsets[self.spec.start:self.spec.stop + 1], dtype=np.float32)
        return DtwLibrary(self.sequences, np.float32)

    def prepare(self, kind: str) -> float:
        """Build the layout of ``kind`` ("excerpts" or "ranking") now; returns the seconds it took."""
        started = time.perf_counter()
        _ = self.excerpt_groups if kind == "excerpts" else self.dtw_library
        return time.perf_counter() - started


class ShardStale(RuntimeError):
    """The library changed under the shard (re-indexed); the client must open it again."""


_SHARDS: dict[tuple, tuple[int, Shard]] = {}
_LOCK = threading.Lock()


def resident_shard(spec: ShardSpec) -> tuple[Shard, bool]:
    """The worker's shard for ``spec``, opened now if it is not resident; ``(shard, was_resident)``."""
    with _LOCK:
        held = _SHARDS.get(spec.key)
        if held is not None and held[0] == spec.generation:
            return held[1], True
        for key in [k for k, (gen, _) in _SHARDS.items() if k[0] == spec.folder and gen != spec.generation]:
            del _SHARDS[key]  # an older generation of this library: its features are stale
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


class _SharedTau:
    """The threshold exchange of one query between shards (see the module docstring)."""

    def __init__(self, channel: str | None, shard: int, shards: int, k: int):
        self.k, self.peers, self.mine, self.last = k, [], None, None
        if channel is None or shards < 2:
            return
        from distributed import Variable, get_client

        client = get_client()
        self.mine = Variable(f"{channel}-{shard}", client=client)
        self.peers = [Variable(f"{channel}-{i}", client=client) for i in range(shards) if i != shard]

    def bound(self, costs: list[float], tau: float) -> float:
        """Publish ``costs`` (this shard's pick costs), read the others'; the lowered ``tau``."""
        if self.mine is None:
            return tau
        if costs != self.last:
            self.mine.set(costs)
            self.last = costs
        pool = list(costs)
        for peer in self.peers:
            try:
                pool += peer.get(timeout=0)
            except Exception:  # noqa: BLE001 -- not published yet (a timeout): that shard adds nothing
                pass
        if len(pool) >= self.k:
            tau = min(tau, float(np.partition(np.asarray(pool, dtype=float), self.k - 1)[self.k - 1]))
        return tau


def search_excerpts_shard(spec: ShardSpec, query, k: int, channel: str | None = None, shard: int = 0,
                          shards: int = 1) -> dict:
    """Task: the k best excerpts of the shard's documents (global document ids), sharing tau on ``channel``."""
    started = time.perf_counter()
    held, resident = resident_shard(spec)
    exchange = _SharedTau(channel, shard, shards, k)
    hits, tau, cells = [], np.inf, 0
    for ids, documents in held.excerpt_groups:
        found, stats = find_excerpts(query, documents, k, tau=tau, document_ids=ids)
        hits = merge_excerpts([hits, found], k)
        cells += stats.cells
        tau = min(tau, stats.tau)
        tau = exchange.bound([h.cost for h in hits], tau)
    return {"hits": hits, "cells": cells, "resident": resident, "seconds": time.perf_counter() - started,
            "tau": tau, "pid": os.getpid(), "worker": _here()}


def rank_shard(spec: ShardSpec, query, k: int, band, normalization: str, strategy: str) -> dict:
    """Task: the k nearest documents of the shard (global indices) by :func:`app.core.retrieval.ranking.rank`."""
    from app.core.retrieval.ranking import rank

    held, resident = resident_shard(spec)
    result = rank(query, held.dtw_library, k, band=band, normalization=normalization, strategy=strategy)
    return {"indices": np.asarray(result.indices) + spec.start, "distances": np.asarray(result.distances),
            "stats": result.stats, "resident": resident, "pid": os.getpid(),
            "worker": _here()}
