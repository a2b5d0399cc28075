"""All-pairs evaluation and batch queries on dask.distributed (a LocalCluster or a scheduler).

The single-process path (:func:`app.core.retrieval.ranking.all_distances`, numba on
every core) is the default and the fastest on one machine; this module is for
libraries that outgrow it.  The work is split by queries: the documents are
scattered to every worker once, each task computes the distances of a chunk
of queries to all documents with the same kernel, so the numbers are exactly
those of the single-process path.

Documents are scattered with ``hash=False``: content-hashed keys would be
shared between two calls with the same data, and the scheduler may release them
(the first call's futures going away) while the second call still needs them
("lost dependencies").
"""

from __future__ import annotations

import importlib.util
from contextlib import contextmanager

import numpy as np

from app.core.retrieval.ranking import Ranking, all_distances, rank


#: What to say when dask is asked for but not installed (it is the optional extra ``xmodal[cluster]``).
MISSING_DASK = ("dask.distributed is not installed; it comes with the extra xmodal[cluster] "
                "(pip install 'xmodal[cluster]'), or run without --distributed/--scheduler")


def dask_missing() -> str | None:
    """:data:`MISSING_DASK` when ``distributed`` cannot be imported here, else None (nothing is imported)."""
    try:
        found = importlib.util.find_spec("distributed") is not None
    except (ImportError, ValueError):
        found = False
    return None if found else MISSING_DASK


SCHEDULER_TIMEOUT_S = 10  # seconds to reach a --scheduler before giving up


@contextmanager
def dask_client(scheduler: str | None = None, *, workers: int | None = None, processes: bool = True,
                threads_per_worker: int = 1):
    """A :class:`distributed.Client`: connected to ``scheduler`` (``"tcp://host:8786"``), or to a new
    :class:`distributed.LocalCluster` of ``workers`` workers (default: one per core) closed on exit.
    """
    client, close = open_client(scheduler, workers=workers, processes=processes,
                                threads_per_worker=threads_per_worker)
    try:
        yield client
    finally:
        close()


def open_client(scheduler: str | None = None, *, workers: int | None = None, processes: bool = True,
                threads_per_worker: int = 1):
    """``(client, close)``: :func:`dask_client`'s client, for a caller that keeps it (the window's cluster
    connection) and closes it later, from any thread, by calling ``close()`` (its LocalCluster too).

    Not a context manager on purpose: ``Client.__exit__`` must run in the context ``__enter__`` ran in,
    and a kept client is opened by one worker thread and closed by another.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        try:  # an unreachable or malformed address is the user's to fix: one line, not a traceback
            _reachable(scheduler)  # before the Client: one that fails to connect leaves its loop thread running
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            from app.io.errors import MotionFileError
            raise MotionFileError("--scheduler", f"cannot connect to the dask scheduler {scheduler!r} "
                                                 f"({type(exc).__name__}: {exc})") from None
        return client, client.close
    # no dashboard; the scheduler's HTTP routes (health, metrics) on any free port: on the default 8787,
    # taken by another cluster, it warned "Port 8787 is already in use" into the user's terminal
    cluster = LocalCluster(n_workers=workers, processes=processes, threads_per_worker=threads_per_worker,
                           dashboard_address=None, scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})
    try:
        client = Client(cluster)
    except BaseException:
        cluster.close()
        raise

    def close() -> None:
        try:
            client.close()
        finally:
            cluster.close()
    return client, close


def _reachable(scheduler: str) -> None:
    """Raise OSError when nothing accepts a TCP connection at a ``tcp://host:port`` ``scheduler`` within
    :data:`SCHEDULER_TIMEOUT_S` (other protocols are left to the Client)."""
    import socket

    if not scheduler.startswith("tcp://"):
        return
    host, _, port = scheduler[len("tcp://"):].rpartition(":")
    if not port.isdigit():
        return
    with socket.create_connection((host.strip("[]"), int(port)), timeout=SCHEDULER_TIMEOUT_S):
        pass


def _chunks(n: int, parts: int) -> list[slice]:
    bounds = np.linspace(0, n, max(1, min(parts, n)) + 1).round().astype(int)
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _n_workers(client) -> int:
    return max(1, len(client.scheduler_info().get("workers", {})))


def distributed_distances(client, chunks_per_worker: int = 2):
    """A distance function for :func:`app.experiments.library_evaluation.evaluate_library` running on ``client``.

    Returns
    -------
    callable
        ``distances(queries, documents, band=None, normalization="none") -> (Q, N) float64``.
    """
    def distances(queries, documents, band=None, normalization="none"):
        queries = [np.array(q) for q in queries]  # plain arrays: memory maps do not travel
        docs = client.scatter([np.array(d) for d in documents], broadcast=True, hash=False)
        futures = [client.submit(all_distances, queries[part], docs, band=band, normalization=normalization,
                                 pure=False)
                   for part in _chunks(len(queries), chunks_per_worker * _n_workers(client))]
        return np.vstack(client.gather(futures))
    return distances


def _rank_many(queries, documents, k, band, normalization) -> list[Ranking]:
    return [rank(q, documents, k, band=band, normalization=normalization) for q in queries]


def distributed_rank(client, queries, documents, k: int = 10, *, band: int | None = None,
                     normalization: str = "none", chunks_per_worker: int = 2) -> list[Ranking]:
    """:func:`app.core.retrieval.ranking.rank` of every query (batch queries), spread over the workers."""
    queries = [np.array(q) for q in queries]
    docs = client.scatter([np.array(d) for d in documents], broadcast=True, hash=False)
    futures = [client.submit(_rank_many, queries[part], docs, k, band, normalization, pure=False)
               for part in _chunks(len(queries), chunks_per_worker * _n_workers(client))]
    return [r for part in client.gather(futures) for r in part]
