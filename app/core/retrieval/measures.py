"""Retrieval measures of the paper (Sect. 4): class confusion, true matches, maximum F-measure.

A *ranking* is an int array (n_queries, K) of document indices, best first
(e.g. :func:`ranking_from_distances` of a DTW distance matrix); documents and
queries carry class labels (any hashable, compared with ``==``).  A document
is a *true match* of a query when their classes are equal.  Pure numpy.
"""

from __future__ import annotations

import numpy as np


def ranking_from_distances(distances) -> np.ndarray:
    """Document indices (n_queries, n_documents) sorted by ascending distance, ties by index."""
    return np.argsort(np.asarray(distances), axis=1, kind="stable")


def _ranked_matches(query_classes, ranking, document_classes):
    query_classes = np.asarray(query_classes)
    ranking = np.asarray(ranking, dtype=np.int64)
    document_classes = np.asarray(document_classes)
    if ranking.ndim != 2 or len(ranking) != len(query_classes):
        raise ValueError(f"ranking must be (n_queries={len(query_classes)}, K), got shape {ranking.shape}")
    ranked = document_classes[ranking]
    return query_classes, ranked, ranked == query_classes[:, None]


def confusion_matrix(query_classes, ranking, document_classes, top: int = 10, classes=None):
    """Class distribution among the ``top`` best-ranked documents, per query class (Fig. 4 b).

    Returns
    -------
    classes : ndarray, (C,)
        Row and column labels (sorted unique labels unless given).
    fractions : ndarray, (C, C)
        ``fractions[r, c]``: of all top-``top`` documents of queries of class
        ``classes[r]``, the fraction of class ``classes[c]``; each row with
        queries sums to 1, rows without queries are 0.
    """
    query_classes, ranked, _ = _ranked_matches(query_classes, ranking, document_classes)
    ranked = ranked[:, :top]
    if classes is None:
        classes = np.unique(np.concatenate([query_classes, np.asarray(document_classes)]))
    classes = np.asarray(classes)
    fractions = np.zeros((len(classes), len(classes)))
    for r, label in enumerate(classes):
        rows = ranked[query_classes == label]
        if rows.size:
            fractions[r] = [(rows == other).sum() / rows.size for other in classes]
    return classes, fractions


def true_match_counts(query_classes, ranking, document_classes, top: int = 10) -> np.ndarray:
    """How many of each query's ``top`` best-ranked documents are true matches (n_queries,) int."""
    _, _, matches = _ranked_matches(query_classes, ranking, document_classes)
    return matches[:, :top].sum(axis=1)


def true_match_distribution(counts, top: int = 10) -> np.ndarray:
    """Histogram (top + 1,) of :func:`true_match_counts`: entry t = queries with exactly t true matches."""
    return np.bincount(np.asarray(counts, dtype=np.int64), minlength=top + 1)


def precision_recall_f(query_classes, ranking, document_classes, max_rank: int | None = None):
    """Precision, recall and F-measure at every rank k = 1..K (Sect. 4.2).

    ``P_k = |T & M_k| / |M_k|``, ``R_k = |T & M_k| / |T|``,
    ``F_k = 2 P_k R_k / (P_k + R_k)`` (0 where both are 0), with ``M_k`` the
    documents up to rank k and ``T`` all documents of the query's class in
    ``document_classes`` (the whole library, not just the ranking).

    Returns
    -------
    precision, recall, f : ndarray, (n_queries, K)
        K = ``max_rank`` or the ranking's width.
    """
    query_classes, _, matches = _ranked_matches(query_classes, ranking, document_classes)
    if max_rank is not None:
        matches = matches[:, :max_rank]
    document_classes = np.asarray(document_classes)
    relevant = np.array([(document_classes == label).sum() for label in query_classes], dtype=float)
    hits = np.cumsum(matches, axis=1)
    ranks = np.arange(1, matches.shape[1] + 1)
    precision = hits / ranks
    with np.errstate(invalid="ignore", divide="ignore"):
        recall = np.where(relevant[:, None] > 0, hits / relevant[:, None], 0.0)
        total = precision + recall
        f = np.where(total > 0, 2 * precision * recall / np.where(total > 0, total, 1), 0.0)
    return precision, recall, f


def max_f_measure(query_classes, ranking, document_classes, max_rank: int | None = None) -> np.ndarray:
    """Maximum F-measure ``F = max_k F_k``, k in 1..K, per query (n_queries,)."""
    return precision_recall_f(query_classes, ranking, document_classes, max_rank)[2].max(axis=1)


def mean_per_class(query_classes, values, classes=None):
    """Average of per-query ``values`` over the queries of each class (Fig. 4 c).

    Returns ``classes`` (C,), ``means`` (C,) (NaN for a class without
    queries) and the average over the classes that have queries.
    """
    query_classes = np.asarray(query_classes)
    values = np.asarray(values, dtype=float)
    classes = np.unique(query_classes) if classes is None else np.asarray(classes)
    means = np.array([values[query_classes == c].mean() if np.any(query_classes == c) else np.nan
                      for c in classes])
    return classes, means, float(np.nanmean(means))
