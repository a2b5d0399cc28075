"""Resident shards, the client side: a library searched on dask workers that keep their part of it.

:class:`ResidentLibrary` splits one feature set of a library folder into
contiguous shards balanced by frames (one per worker by default), places each on
a worker, and sends the workers only :class:`app.io.cluster.resident.ShardSpec`
(a path, a generation, a document range) and the query.  Each worker opens its
shard from the folder once and keeps it (:mod:`app.io.cluster.resident`), so the
documents never cross the network, not even on the first query.

Results are merged exactly: the excerpt search by
:func:`app.core.dtw.excerpt.search.merge_excerpts` (excerpts never cross
documents), the whole-document ranking by the k smallest ``(distance, index)``
of the shards' own top-k (each shard's is exact, ties to the smaller index as in
the single-process search).

Faults: a shard task is pinned to its worker but allowed elsewhere, so when
that worker dies the scheduler runs it on a survivor, which opens the shard
from the folder and answers; the placement then follows.  If no worker is left,
or a task fails for good, the query raises :class:`ShardError` with one line --
never a merge of the shards that did answer.
"""

from __future__ import annotations

import pickle
import time
import uuid
from pathlib import Path

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import Excerpt, merge_excerpts
from app.core.dtw.search.topk import SearchStats
from app.core.retrieval.ranking import Ranking, choose_strategy
from app.io.cluster.resident import ShardSpec, drop_shards, load_shard, rank_shard, search_excerpts_shard


class ShardError(RuntimeError):
    """A sharded query could not be answered completely (its message is one line for the user)."""


class ShardsCancelled(ShardError):
    """The caller's ``should_stop`` asked a query to stop: its tasks were cancelled, nothing was merged."""


class ResidentLibrary:
    """One feature set of a library, in shards resident on the workers of ``client``.

    Parameters
    ----------
    client : distributed.Client
    folder : path
        The library folder; every worker must be able to read it at the same path.
    feature_set : str
    shards_per_worker : int
    no_worker_grace_s : float
        How long a query waits with no worker at all before it fails.
    """

    def __init__(self, client, folder, feature_set: str, shards_per_worker: int = 1,
                 no_worker_grace_s: float = 10.0):
        self.client, self.feature_set = client, feature_set
        self.folder = str(Path(folder).resolve())
        self.shards_per_worker, self.grace = max(1, shards_per_worker), no_worker_grace_s
        self.payload_bytes = 0  # pickled task arguments of the last query (what the client sends)
        self.channel = f"xmodal-tau-{uuid.uuid4().hex}"  # the shards' threshold exchange, reused by every query
        self._open()

    def _open(self) -> None:
        from app.io.library import MotionLibrary

        library = MotionLibrary(self.folder)
        self.generation, self.rate = library.generation, library.rate
        self.collection = library.features(self.feature_set)
        if not len(self.collection):
            raise ShardError(f"{self.folder}: holds no documents with the {self.feature_set} features")
        self.lengths = np.array([len(s) for s in self.collection.sequences])
        workers = self._workers()
        count = min(len(self.lengths), self.shards_per_worker * len(workers))
        self.specs = [ShardSpec(self.folder, self.generation, self.feature_set, i, count)
                      for i in range(count)]
        self.placement = [workers[i % len(workers)] for i in range(len(self.specs))]
        if len(self.specs) > 1:  # the threshold exchange's variables, read by the shards without waiting
            from distributed import Variable

            for i in range(len(self.specs)):
                Variable(f"{self.channel}-{i}", client=self.client).set([])

    def _workers(self, wait_s: float | None = None) -> list[str]:
        deadline = time.monotonic() + (self.grace if wait_s is None else wait_s)
        while True:
            workers = sorted(self.client.scheduler_info().get("workers", {}))
            if workers:
                return workers
            if time.monotonic() > deadline:
                raise ShardError(f"no dask worker is connected to {self.client.scheduler.address}")
            time.sleep(0.1)

    def _current(self) -> None:
        """Re-open when the library was re-indexed; move shards off workers that left."""
        from app.io.library.catalog import Catalog

        with Catalog(self.folder, reader=True) as catalog:
            generation = catalog.generation
        if generation != self.generation:
            self._open()
            return
        workers = self._workers()
        for i, where in enumerate(self.placement):
            if where not in workers:
                self.placement[i] = min(workers, key=self.placement.count)

    def load(self, kinds=("excerpts",), progress=None, should_stop=None) -> list[dict]:
        """Make every shard resident with the layouts ``kinds`` ("excerpts", "ranking"); per shard what it took.

        ``progress(done, total)`` and ``should_stop()``: as in :meth:`_run`.
        """
        self._current()
        return self._run(load_shard, [(spec, tuple(kinds)) for spec in self.specs], progress, should_stop)

    def drop(self) -> None:
        """Forget the resident shards on every worker (a cold start for a benchmark)."""
        self.client.run(drop_shards)

    def excerpts(self, query, k: int, share_tau: bool = True, rule: ExcerptRule = ExcerptRule(),
                 progress=None, should_stop=None) -> list[Excerpt]:
        """The k best excerpts of the library for ``query`` (n, d) under ``rule``, as the single-process search.

        With ``should_stop`` a stop event goes with the query: the running shards stop between their
        documents when it is set (:meth:`_run`).
        """
        self._current()
        query = np.ascontiguousarray(query, dtype=np.float64)
        channel = self.channel if share_tau and len(self.specs) > 1 else None
        query_id = uuid.uuid4().hex
        stop = f"xmodal-stop-{query_id}" if should_stop is not None else None
        arguments = [(spec, query, k, channel, i, len(self.specs), rule, query_id, stop)
                     for i, spec in enumerate(self.specs)]
        parts = self._run(search_excerpts_shard, arguments, progress, should_stop, stop)
        self.last = parts
        return merge_excerpts([p["hits"] for p in parts], k)

    def rank(self, query, k: int = 10, *, band: int | None = None, normalization: str = "none",
             strategy: str = "auto", progress=None, should_stop=None) -> Ranking:
        """The k nearest documents, as :func:`app.core.retrieval.ranking.rank` of the whole library.

        ``progress``, ``should_stop``: as in :meth:`_run` (a shard's ranking runs to its end once started).
        """
        self._current()
        if strategy == "auto":  # chosen for the whole library, as the single process does, not per shard
            strategy = choose_strategy(self)
        query = np.ascontiguousarray(query)
        parts = self._run(rank_shard, [(spec, query, k, band, normalization, strategy) for spec in self.specs],
                          progress, should_stop)
        self.last = parts
        indices = np.concatenate([p["indices"] for p in parts])
        distances = np.concatenate([p["distances"] for p in parts])
        order = np.lexsort((indices, distances))[:min(k, len(self.lengths))]
        stats = [p["stats"] for p in parts]
        total = SearchStats(sum(s.n_documents for s in stats), sum(s.pruned_by_query_envelope for s in stats),
                            sum(s.pruned_by_document_envelope for s in stats), sum(s.dtw_started for s in stats),
                            sum(s.dtw_abandoned for s in stats), stats[0].bounds)
        return Ranking(indices[order], distances[order], total)

    def _run(self, function, arguments: list[tuple], progress=None, should_stop=None, stop: str | None = None) -> list:
        """``function(*args)`` per shard on its worker; every result, or :class:`ShardError`.

        ``progress(done, total)`` is called with the shards answered whenever that changes;
        ``should_stop()`` is polled while waiting: when it is true the dask event ``stop`` (if any) is set
        for the running shards to see, every task is cancelled and :class:`ShardsCancelled` raised.
        """
        from distributed import wait

        self.payload_bytes = sum(len(pickle.dumps(args, protocol=5)) for args in arguments)
        futures = [self.client.submit(function, *args, workers=[where], allow_other_workers=True, pure=False)
                   for args, where in zip(arguments, self.placement)]
        try:
            lonely_since, answered = None, -1
            while True:
                done = sum(f.done() for f in futures)
                if progress is not None and done != answered:
                    answered = done
                    progress(done, len(futures))
                if should_stop is not None and should_stop():
                    self._cancel(futures, stop)
                if _wait_some(wait, futures):
                    break
                if self.client.scheduler_info().get("workers"):
                    lonely_since = None
                elif lonely_since is None:
                    lonely_since = time.monotonic()
                elif time.monotonic() - lonely_since > self.grace:
                    unanswered = sum(not f.done() for f in futures)
                    raise ShardError(f"every dask worker of {self.client.scheduler.address} is gone; "
                                     f"{unanswered} of {len(futures)} shards unanswered, no partial result")
            for i, future in enumerate(futures):
                if future.status == "error":
                    exc = future.exception()
                    if isinstance(exc, ValueError):
                        raise exc
                    raise ShardError(f"shard {i + 1} of {len(futures)} of {self.folder} failed: "
                                     f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
            results = self.client.gather(futures)  # one round trip for all
        finally:
            for future in futures:
                future.release()
        for i, result in enumerate(results):
            self.placement[i] = result.get("worker", self.placement[i])
        if progress is not None:
            progress(len(results), len(results))
        return results

    def _cancel(self, futures, stop: str | None) -> None:
        """Tell the running shards to stop (event ``stop``), cancel every task; raises :class:`ShardsCancelled`."""
        from distributed import Event

        if stop is not None:  # left set (one entry on the scheduler): a shard may be in a long group still
            Event(stop, client=self.client).set()
        self.client.cancel(futures)
        raise ShardsCancelled(f"search on {self.client.scheduler.address} cancelled")


def _wait_some(wait, futures) -> bool:
    """Wait up to half a second for every future; whether all are done."""
    try:
        wait(futures, timeout=0.5)
    except TimeoutError:
        pass
    return all(f.done() for f in futures)
