"""A search on resident shards (:class:`app.io.cluster.shards.ResidentLibrary`), for :mod:`.service`.

The workers open the library folder themselves and keep their shard; the query
carries only its features.  Shards hold every sensor's columns, so a query
comparing a subset of the body places, and the feedback re-ranking, are searched
on one process.
"""

from __future__ import annotations

from app.io.errors import MotionFileError
from app.io.library.excerpt_search import search_excerpts
from app.state.retrieval.query import Query, query_sequence


def sharded_refusal(options) -> str | None:
    """Why ``options`` cannot be searched on resident shards (one line), or None."""
    from app.io.cluster.ranking import dask_missing

    if dask_missing():
        return dask_missing()
    if options.workers is not None and options.workers < 1:
        return f"--workers must be at least 1, not {options.workers}"
    if options.feedback:
        return "--feedback re-ranks on one process; leave it out with --scheduler/--distributed"
    return None


def sharded_search(query: Query, collection, options, k: int, cluster=None, progress=None, should_stop=None):
    """``(ranking, hits)`` of ``query`` over ``collection`` on the cluster ``options`` name (one is None);
    the time of the search alone as a third value (not the cluster's start-up).

    ``cluster``: a connected :class:`app.state.retrieval.cluster.ClusterConnection` (the window's, kept
    between searches) instead of a client opened for this one search.  ``progress(done, total, message)``
    is told the connection, the shards loaded and the shards answered; ``should_stop()`` cancels
    (:class:`app.io.cluster.shards.ShardsCancelled`, as a one-line :class:`MotionFileError`).
    """
    from app.io.cluster.ranking import dask_client
    from app.io.cluster.shards import ResidentLibrary, ShardError

    if not query.all_sensors:
        raise MotionFileError(query.name, "resident shards compare all five sensors; leave out --sensors with "
                                          "--scheduler/--distributed")
    if collection.folder is None:
        raise MotionFileError(query.name, "resident shards need a library folder")
    sequence = query_sequence(query, collection.feature_set)
    where = options.scheduler or "LocalCluster"
    kind = "ranking" if options.mode == "documents" else "excerpts"
    try:
        if cluster is not None:
            where = cluster.choice.describe()
            shards = cluster.shards(collection.folder, collection.feature_set, kind, progress, should_stop)
            return _search(shards, where, sequence, collection, options, k, progress, should_stop)
        with dask_client(options.scheduler, workers=options.workers) as client:
            shards = ResidentLibrary(client, collection.folder, collection.feature_set)
            return _search(shards, where, sequence, collection, options, k, progress, should_stop)
    except ShardError as exc:
        raise MotionFileError(where, str(exc)) from None
    except ValueError as exc:
        raise MotionFileError(query.name, str(exc)) from None
    except OSError as exc:  # the scheduler cannot be reached (distributed raises OSError subclasses)
        raise MotionFileError(where, f"cannot connect: {str(exc).splitlines()[0]}") from None


def _search(shards, where: str, sequence, collection, options, k: int, progress, should_stop):
    """The ranking or the excerpts on ``shards`` (a ResidentLibrary on ``where``); ``(ranking, hits, seconds)``."""
    import time

    shards_answered = None
    if progress is not None:
        def shards_answered(done, total):
            progress(done, total, f"{done}/{total} shards answered on {where}")
    start = time.perf_counter()
    if options.mode == "documents":
        ranking = shards.rank(sequence, len(collection) if options.k is None else options.k,
                              band=options.band, normalization=options.normalization,
                              strategy=options.strategy, progress=shards_answered, should_stop=should_stop)
        return ranking, None, time.perf_counter() - start
    hits, _ = search_excerpts(collection, sequence, k, rule=options.excerpt_rule, shards=shards,
                              progress=shards_answered, should_stop=should_stop)
    return None, hits, time.perf_counter() - start

