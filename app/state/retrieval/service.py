"""One search service for the window and ``xmodal query``: a query description and options in, hits out.

The retrieval panel (in a worker) and the command line both call :func:`search`
with a :class:`~app.state.retrieval.query.QueryDescription` and
:class:`SearchOptions`; :func:`refusal` is the one rule of which combinations
are searched, so both accept and refuse the same ones with the same line.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from app.core.dtw.excerpt.rule import COSTS, TEMPOS, ExcerptRule
from app.core.dtw.pair.inputs import NORMALIZATIONS
from app.io.errors import MotionFileError
from app.io.limits import InvalidValue, check_feedback, check_feedback_weight, check_k
from app.state.retrieval.excerpts import EXCERPTS_K, excerpts_of_query
from app.state.retrieval.query import Query, QueryDescription, build_query
from app.state.retrieval.search import rank_query

MODES = ("documents", "excerpts")  # rank whole documents / find the best excerpts of (long) documents
STRATEGIES = ("auto", "pruned", "exhaustive")


@dataclass(frozen=True)
class SearchOptions:
    """How to search: what to find, how many, with which DTW.

    Attributes
    ----------
    mode : str
        ``"documents"`` (rank whole documents) or ``"excerpts"`` (subsequence DTW).
    k : int or None
        How many documents or excerpts; None: every document (a ranking), :data:`EXCERPTS_K` excerpts.
    band : int or None
        Sakoe-Chiba radius in frames at the library rate (rankings).
    normalization, strategy : str
        As :func:`app.core.retrieval.ranking.rank` (rankings).
    feedback : int
        Re-rank by the query's ``feedback`` nearest documents (0: off; rankings only).
    feedback_weight : float
    scheduler : str or None
        Search resident shards of the library on this dask scheduler's workers.
    distributed : bool
        Search resident shards on a dask LocalCluster.
    excerpt_tempo, excerpt_cost : int, str
        The excerpt rule (:class:`~app.core.dtw.excerpt.rule.ExcerptRule`): the largest speed ratio of a
        match (3: 1/3x to 3x; 2: 1/2x to 2x) and the cost (``"per-frame"``, ``"normalized"``, ``"accumulated"``).
    workers : int or None
        Workers of that LocalCluster (default: one per core).
    """

    mode: str = "documents"
    k: int | None = None
    band: int | None = None
    normalization: str = "none"
    strategy: str = "auto"
    feedback: int = 0
    feedback_weight: float = 1.0
    scheduler: str | None = None
    distributed: bool = False
    excerpt_tempo: int = 3
    excerpt_cost: str = "per-frame"
    workers: int | None = None

    @property
    def sharded(self) -> bool:
        return bool(self.scheduler or self.distributed or self.workers)

    @property
    def excerpt_rule(self) -> ExcerptRule:
        return ExcerptRule(self.excerpt_tempo, self.excerpt_cost)


def refusal(options: SearchOptions) -> str | None:
    """Why ``options`` cannot be searched (one line naming the command line's argument), or None.

    A sensor subset goes with every mode (rankings and excerpts both compare the subset's
    columns), so it is not refused here.
    """
    if options.mode not in MODES:
        return f"find {options.mode!r}: choose one of {', '.join(MODES)}"
    # the command line checks these numbers with the same rules before it gets here: one reason for both
    for option, value, check in (("-k", options.k, check_k), ("--feedback", options.feedback, check_feedback),
                                 ("--feedback-weight", options.feedback_weight, check_feedback_weight)):
        if value is not None:
            try:
                check(value, option)
            except InvalidValue as exc:
                return f"{option}: {exc.problem}"
    if options.normalization not in NORMALIZATIONS or options.strategy not in STRATEGIES:
        return f"--normalization {options.normalization} --strategy {options.strategy}: unknown"
    if options.excerpt_tempo not in TEMPOS or options.excerpt_cost not in COSTS:
        return (f"--excerpt-tempo {options.excerpt_tempo} --excerpt-cost {options.excerpt_cost}: choose a tempo of "
                f"{' or '.join(map(str, TEMPOS))} and a cost of {', '.join(COSTS)}")
    if options.mode == "excerpts" and options.feedback:
        return "--feedback ranks whole documents; leave it out with --excerpts"
    if options.sharded:
        from app.state.retrieval.sharded import sharded_refusal
        return sharded_refusal(options)
    return None


@dataclass(frozen=True, eq=False)
class Found:
    """What one search found.

    Attributes
    ----------
    query : Query
    options : SearchOptions
    ranking : Ranking or None
        With ``mode == "documents"``.
    hits : list of ExcerptHit or None
        With ``mode == "excerpts"``.
    excerpt_stats : ExcerptStats or None
        Of a local excerpt search.
    seconds : float
        Wall time of the search alone (not of building the query).
    """

    query: Query
    options: SearchOptions
    ranking: object = None
    hits: list | None = None
    excerpt_stats: object = None
    seconds: float = 0.0


def search(description: QueryDescription | None, collection, options: SearchOptions, rate: float,
           query: Query | None = None, cluster=None, progress=None, should_stop=None) -> Found:
    """Build the query of ``description`` (unless ``query`` is given: a cached one) and search ``collection``.

    Parameters
    ----------
    description : QueryDescription or None
        Where the query comes from (unused when ``query`` is given).
    collection : FeatureCollection
        The library's documents of one feature set.
    options : SearchOptions
    rate : float
        The library's rate, Hz (the query's features are computed at it).
    cluster : ClusterConnection, optional
        With sharded ``options``: the connection kept between searches (the window's,
        :mod:`app.state.retrieval.cluster`); without it each sharded search opens its own client.
    progress, should_stop : callable, optional
        ``progress(done, total, message)`` and ``should_stop()`` of a sharded search (connecting, shards
        loaded, shards answered; a cancel stops the cluster's tasks).  A local search ignores them.

    Raises
    ------
    MotionFileError
        The options are refused (:func:`refusal`), or the query cannot be built or searched.
    """
    why = refusal(options)
    if why:
        raise MotionFileError(description.what if description is not None else query.name, why)
    if query is None:
        query = build_query(description, rate)
    k = EXCERPTS_K if options.k is None else options.k
    if options.sharded:
        from app.state.retrieval.sharded import sharded_search
        ranking, hits, seconds = sharded_search(query, collection, options, k, cluster, progress, should_stop)
        return Found(query, options, ranking=ranking, hits=hits, seconds=seconds)
    start = time.perf_counter()
    if options.mode == "documents":
        ranking = rank_query(query, collection, options.k, band=options.band, normalization=options.normalization,
                             strategy=options.strategy, feedback=options.feedback,
                             feedback_weight=options.feedback_weight)
        return Found(query, options, ranking=ranking, seconds=time.perf_counter() - start)
    hits, stats = excerpts_of_query(query, collection, k, rule=options.excerpt_rule)
    return Found(query, options, hits=hits, excerpt_stats=stats, seconds=time.perf_counter() - start)
