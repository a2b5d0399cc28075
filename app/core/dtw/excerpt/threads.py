"""Excerpt search on several cores of one process: threads over disjoint documents, sharing tau.

The scan kernels release the GIL, so threads of one process scan in parallel.
Each thread runs :func:`app.core.dtw.excerpt.search.find_excerpts` over the
documents it takes, one at a time, from a :class:`DocumentQueue` (the seed's
documents first, the coarse search's best places, then the rest longest first):
a thread that is slowed (a heavier document, a busy core) takes fewer, so the
threads end together whatever the documents cost; after each document it
hands its picks to a :class:`PickPool` and takes the k-th smallest cost of all
threads' picks as its threshold when that is lower.  Every pick is a pick of
the single-process greedy choice and the threads hold disjoint documents, so
that k-th cost bounds the final one (the argument of
:mod:`app.io.cluster.tau_exchange`); the merge of the threads' results is exact.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import Excerpt, ExcerptStats, _prepare, find_excerpts, merge_excerpts


def pooled_bound(pools, k: int, tau: float) -> float:
    """``tau`` lowered to the k-th smallest cost of the picks of disjoint parts (each list in ``pools``): a bound
    of the final k-th cost (every pick is one of the single-process greedy choice); ``tau`` with fewer than k."""
    pool = [c for picks in pools for c in picks]
    if len(pool) < k:
        return tau
    return min(tau, float(np.partition(np.asarray(pool, dtype=float), k - 1)[k - 1]))


class DocumentQueue:
    """The documents' positions in scan order, each handed to the one thread that asks for it next."""

    def __init__(self, order):
        self._order, self._next, self._lock = list(order), 0, threading.Lock()

    def take(self, counter: list[int]):
        """The positions this thread gets, as it asks (an iterator for ``find_excerpts(order=...)``);
        ``counter[0]`` counts them."""
        while True:
            with self._lock:
                if self._next >= len(self._order):
                    return
                index = self._order[self._next]
                self._next += 1
            counter[0] += 1
            yield index


class PickPool:
    """The current picks of every thread of one search; :meth:`exchange` is ``find_excerpts``' hook."""

    def __init__(self, k: int, parts: int):
        self.k, self.picks, self._lock = k, [[] for _ in range(parts)], threading.Lock()

    def exchange(self, part: int):
        def hand_over(costs: list[float], tau: float) -> float:
            with self._lock:
                self.picks[part] = costs
                pools = list(self.picks)
            return pooled_bound(pools, self.k, tau)

        return hand_over


def find_excerpts_threaded(query, documents, k: int, threads: int = 2, rule: ExcerptRule = ExcerptRule(),
                           profile: bool = False, seed: bool | None = None) -> tuple[list[Excerpt], ExcerptStats]:
    """:func:`~app.core.dtw.excerpt.search.find_excerpts` on ``threads`` threads; the same hits.

    Returns the hits and the summed statistics (``tau``: the lowest final threshold of the threads).
    ``seed``: as :func:`~app.core.dtw.excerpt.search.find_excerpts`' (its coarse search on the same threads).
    ``profile``: ``stats.extra`` gets ``seed_s`` (before the threads start) and per thread ``threads``: its
    cells, documents, CPU seconds, the seconds from the call to its end and its own profile
    (``find_excerpts(profile=True)``).
    """
    began = time.perf_counter()
    from app.core.dtw.excerpt.seed import seeded_start

    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    q, docs = _prepare(query, documents)
    tau, _, first = seeded_start(q, docs, k, rule, seed, threads)
    seen = set(first)
    # the rest longest first: the last ones taken are short, the threads end close together
    order = first + sorted((i for i in range(len(docs)) if i not in seen), key=lambda i: -docs.lengths[i])
    parts = max(1, min(threads, len(order)))
    queue, taken = DocumentQueue(order), [[0] for _ in range(parts)]
    pool = PickPool(k, parts)
    results: list = [None] * parts
    seeded, timing = time.perf_counter() - began, [None] * parts

    def run(p: int) -> None:
        cpu = time.thread_time()
        try:
            results[p] = find_excerpts(q, docs, k, tau=tau, rule=rule, seed=False, exchange=pool.exchange(p),
                                       order=queue.take(taken[p]), profile=profile)
        except BaseException as exc:  # noqa: BLE001 -- raised in the caller below
            results[p] = exc
        timing[p] = {"documents": taken[p][0], "cpu_s": time.thread_time() - cpu,
                     "end_s": time.perf_counter() - began}

    workers = [threading.Thread(target=run, args=(p,), daemon=True) for p in range(1, parts)]
    for worker in workers:
        worker.start()
    run(0)
    for worker in workers:
        worker.join()
    for result in results:
        if isinstance(result, BaseException):
            raise result
    stats = ExcerptStats(sum(r[1].cells for r in results), len(q) * sum(docs.lengths),
                         sum(r[1].columns for r in results), sum(r[1].blocks_skipped for r in results),
                         min(r[1].tau for r in results))
    if profile:
        stats.extra = {"seed_s": seeded, "threads": [{"cells": r[1].cells, **t, **r[1].extra}
                                                     for r, t in zip(results, timing)]}
    return merge_excerpts([r[0] for r in results], k), stats
