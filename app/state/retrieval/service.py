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
        Search excerpt shards on this dask scheduler.
    distributed : bool
        Search excerpt shards on a dask LocalCluster.
    excerpt_tempo, excerpt_cost : int, str
        The excerpt rule (:class:`~app.core.dtw.excerpt.rule.ExcerptRule`): the largest speed ratio of a
        match (3: 1/3x to 3x; 2: 1/2x to 2x) and the cost (``"per-frame"``, ``"normalized"``, ``"accumulated"``).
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

    @property
    def sharded(self) -> bool:
        return bool(self.scheduler or self.distributed)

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
    if options.k is not None and options.k < 1:
        return f"-k must be at least 1, not {options.k}"
    if options.feedback < 0 or options.feedback_weight <= 0:
        return (f"--feedback {options.feedback} --feedback-weight {options.feedback_weight:g}: "
                "M must be >= 0 and W > 0")
    if options.normalization not in NORMALIZATIONS or options.strategy not in STRATEGIES:
        return f"--normalization {options.normalization} --strategy {options.strategy}: unknown"
    if options.excerpt_tempo not in TEMPOS or options.excerpt_cost not in COSTS:
        return (f"--excerpt-tempo {options.excerpt_tempo} --excerpt-cost {options.excerpt_cost}: choose a tempo of "
                f"{' or '.join(map(str, TEMPOS))} and a cost of {', '.join(COSTS)}")
    if options.mode == "excerpts":
        if options.feedback:
            return "--feedback ranks whole documents; leave it out with --excerpts"
    elif options.sharded:
        return "--scheduler and --distributed search excerpts; use them with --excerpts"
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
           query: Query | None = None) -> Found:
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
    start = time.perf_counter()
    if options.mode == "documents":
        ranking = rank_query(query, collection, options.k, band=options.band, normalization=options.normalization,
                             strategy=options.strategy, feedback=options.feedback,
                             feedback_weight=options.feedback_weight)
        return Found(query, options, ranking=ranking, seconds=time.perf_counter() - start)
    k = EXCERPTS_K if options.k is None else options.k
    if options.sharded:
        from app.io.cluster.ranking import dask_client
        with dask_client(options.scheduler) as client:
            start = time.perf_counter()  # the cluster's start-up is not the search's
            hits, stats = excerpts_of_query(query, collection, k, client, options.excerpt_rule)
    else:
        hits, stats = excerpts_of_query(query, collection, k, rule=options.excerpt_rule)
    return Found(query, options, hits=hits, excerpt_stats=stats, seconds=time.perf_counter() - start)
