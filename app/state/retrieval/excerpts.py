"""Excerpt search for the retrieval panel, without Qt: the k best excerpts of long takes, and their pairs.

The search is :func:`app.io.library.excerpt_search.search_excerpts` (exact
slope-limited subsequence DTW, free start and end in each document).  A hit
plays against the query along the path of the query through the excerpt's
frames, ``document[start:end + 1]``, under the same slope limit
(:func:`app.core.dtw.excerpt_warping_path`): the subsequence match's own path,
shifted by ``start``, with the excerpt's cost bit for bit.
"""

from __future__ import annotations

import numpy as np

from app.core.dtw import excerpt_warping_path
from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import ExcerptStats, no_excerpt_reason
from app.io.errors import MotionFileError
from app.io.library.excerpt_search import ExcerptHit, search_excerpts
from app.state.document import MotionDocument
from app.state.retrieval.pairs import PairData, open_pair
from app.state.retrieval.query import Query, query_sequence
from app.state.retrieval.search import Alignment, align
from app.state.retrieval.sensors import document_columns, subset_documents

EXCERPTS_K = 10  # hits the panel asks for: a screenful, and the pruned search stays cheap


def excerpts_of_query(query: Query, collection, k: int = EXCERPTS_K, client=None, rule: ExcerptRule = ExcerptRule()
                      ) -> tuple[list[ExcerptHit], ExcerptStats | None]:
    """The ``k`` best separate excerpts of ``collection``'s documents for ``query``, cheapest first, under ``rule``.

    A query comparing some of the five body places searches those columns of every document
    (:func:`~app.state.retrieval.sensors.subset_documents`), locally or sharded on the dask ``client``.

    Returns
    -------
    hits : list of ExcerptHit
    stats : ExcerptStats or None
        The pruning figures of a local search (None from dask).

    Raises
    ------
    MotionFileError
        The query has no features of the collection's set, or ``k`` < 1.
    """
    sequence = query_sequence(query, collection.feature_set)
    try:
        return search_excerpts(collection, sequence, k, client, subset_documents(collection, query.sensors), rule)
    except ValueError as exc:
        raise MotionFileError(query.name, str(exc)) from None


def nothing_found(query: Query, collection, rule: ExcerptRule = ExcerptRule()) -> str:
    """The status when a search found no excerpt: why (e.g. every document is shorter than a third of the query)."""
    return no_excerpt_reason(len(query_sequence(query, collection.feature_set)), [len(s) for s in collection.sequences],
                             rule)


def excerpt_alignment(query: Query, feature_set: str, match_sequence: np.ndarray, hit: ExcerptHit,
                      rate: float) -> Alignment:
    """DTW of the query against the excerpt's frames (library rate): path (0, 0) to (n-1, end-start).

    Parameters
    ----------
    match_sequence : (m, d) float
        The whole document's features (all five sensors; the query's columns are taken).
    hit : ExcerptHit
        ``hit.excerpt.start .. end`` are frames of ``match_sequence``.
    """
    cut = document_columns(query.sensors, feature_set, match_sequence)[hit.excerpt.start:hit.excerpt.end + 1]
    return align(query_sequence(query, feature_set), cut, rate,
                 warp=lambda q, d: excerpt_warping_path(q, d, hit.rule))


def match_frame(hit: ExcerptHit, document_rate: float) -> int:
    """The frame of the hit's document (at its own rate) where the excerpt starts."""
    return int(round(hit.start_s * document_rate))


def prepare_excerpt_pair(query: Query, query_document: MotionDocument | None, query_path: str | None,
                         hit: ExcerptHit, match_sequence: np.ndarray, feature_set: str, rate: float) -> PairData:
    """Load the hit's long take (and the query's file unless shown) and align the query with the excerpt.

    The pair's ``match_start`` is the excerpt's first frame in the take, so playback
    shows the take from there along the path.
    """
    query_document, match_document, query_label = open_pair(query, query_document, query_path, hit.record.path)
    alignment = excerpt_alignment(query, feature_set, match_sequence, hit, rate)
    match_label = (f"excerpt {hit.start_s:.2f}–{hit.end_s:.2f} s of {hit.record.name} "
                   f"({hit.record.label}), DTW {alignment.distance:.2f}")
    return PairData(query_document, match_document, query.start_frame, alignment, query_label, match_label,
                    match_frame(hit, match_document.rate))
