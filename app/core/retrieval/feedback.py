"""Pseudo-relevance feedback: the query's nearest documents re-rank the library.

A cross-modal query (measured sensors) is compared with virtual-sensor
documents; documents of one class resemble each other more than they resemble
a query of another modality and another performer.  Pseudo-relevance feedback,
the classic query-expansion step of text retrieval (Rocchio; "blind" feedback:
no user marks anything), uses that: the ``m`` documents nearest to the query
are taken as relevant, and every document's distance gets the mean of its
distances to them, weighted by ``w``::

    d'(q, x) = d(q, x) + w · mean_{y ∈ N_m(q)} d(y, x)

``N_m(q)`` are the ``m`` nearest documents by ``d``.  With ``m = 1`` the nearest
document keeps rank 1 (its feedback term is ``d(y, y) = 0``), and ``w = 0`` is
plain DTW ranking.  ``m`` and ``w`` are settings like
any other: the validation protocol (:mod:`app.core.retrieval.validation`)
chooses them by leave-one-actor-out on the database actors.

The document-document distances ``d(y, x)`` are DTW distances under the same
settings as ``d(q, x)`` (same features, standardisation, normalisation, band).

Pure numpy.
"""

from __future__ import annotations

import numpy as np


def nearest(query_distances: np.ndarray, m: int) -> np.ndarray:
    """(Q, m) int: the ``m`` nearest documents of each query (ties: the smaller index first)."""
    d = np.atleast_2d(np.asarray(query_distances, dtype=float))
    if not 1 <= m <= d.shape[1]:
        raise ValueError(f"feedback from {m} documents needs 1 to {d.shape[1]} of them")
    return np.argsort(d, axis=1, kind="stable")[:, :m]


def with_feedback(query_distances: np.ndarray, document_distances: np.ndarray, m: int,
                  weight: float) -> np.ndarray:
    """Distances after pseudo-relevance feedback (the module docstring's ``d'``).

    Parameters
    ----------
    query_distances : (Q, N) or (N,) float
        ``d(q, x)``: every query to every document.
    document_distances : (N, N) float, or (Q, m, N)
        ``d(y, x)``: every document to every document; or, per query, only the rows of
        its ``m`` nearest documents (what a single query computes: ``m`` x N DTW runs).
    m : int
        How many nearest documents give feedback (0 = none: ``query_distances`` returned).
    weight : float
        ``w`` >= 0.

    Returns
    -------
    (Q, N) or (N,) float64, like ``query_distances``.
    """
    d = np.asarray(query_distances, dtype=float)
    if m == 0 or weight == 0:
        return d.copy()
    if weight < 0:
        raise ValueError(f"the feedback weight must be >= 0, got {weight}")
    single = d.ndim == 1
    d2 = np.atleast_2d(d)
    rows = np.asarray(document_distances, dtype=float)
    if rows.ndim == 2:
        if rows.shape != (d2.shape[1], d2.shape[1]):
            raise ValueError(f"document distances {rows.shape} for {d2.shape[1]} documents")
        rows = rows[nearest(d2, m)]  # (Q, m, N)
    elif rows.shape != (d2.shape[0], m, d2.shape[1]):
        raise ValueError(f"feedback rows {rows.shape}, expected {(d2.shape[0], m, d2.shape[1])}")
    out = d2 + weight * rows.mean(axis=1)
    return out[0] if single else out


def rank_with_feedback(query: np.ndarray, documents, sequences, k: int, m: int, weight: float, *,
                       band: int | None = None, normalization: str = "none"):
    """The ``k`` nearest documents of one query after feedback from its ``m`` nearest (exact).

    Parameters
    ----------
    query : (n, d) array
    documents : DtwLibrary or sequence of (m_i, d) arrays
        As for :func:`app.core.retrieval.ranking.rank`.
    sequences : sequence of (m_i, d) arrays
        The same documents as arrays (the ``m`` nearest become queries themselves).
    k, m, weight, band, normalization
        See :func:`with_feedback` and :func:`~app.core.retrieval.ranking.rank`.

    Returns
    -------
    Ranking
        Distances are the feedback distances ``d'``; ``(m + 1) x N`` DTW runs.
    """
    from app.core.dtw import SearchStats
    from app.core.retrieval.ranking import Ranking, rank

    n = len(sequences)

    def row(x):
        ranked = rank(x, documents, k=n, band=band, normalization=normalization, strategy="exhaustive")
        out = np.empty(n)
        out[ranked.indices] = ranked.distances
        return out

    direct = row(query)
    top = nearest(direct, m)[0]
    scored = with_feedback(direct, np.stack([row(sequences[i]) for i in top])[None], m, weight)
    order = np.argsort(scored, kind="stable")[:k]
    runs = n * (m + 1)
    stats = SearchStats(n_documents=n, pruned_by_query_envelope=0, pruned_by_document_envelope=0, dtw_started=runs,
                        dtw_abandoned=0, bounds=f"none (feedback from the {m} nearest: {runs} DTW runs)")
    return Ranking(order, scored[order], stats)
