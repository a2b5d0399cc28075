"""Cross-modal retrieval (Sect. 4): rank library documents for a query, evaluate rankings.

**Ranking distance.** Documents are ranked by the DTW distance of
:mod:`app.core.dtw` between the query's and the document's feature sequences
(both at the library rate, Euclidean local cost, steps (1,0), (0,1), (1,1)).
The default ``normalization="none"`` is the paper's classical DTW: the
accumulated cost ``D(n, m)``, which favours short documents (fewer cells to
sum); ``"path_length"`` divides by the optimal path's length (average cost per
aligned frame pair) and ``"n_plus_m"`` by ``n + m``.  ``band`` is an optional
Sakoe-Chiba radius in frames.

:func:`rank` is exact top-k search (lower bounds and early abandoning, the same
result as ranking every document); :func:`all_distances` the full query x
document matrix that :func:`app.core.retrieval.evaluation.evaluate` turns into
the paper's measures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.dtw import DtwLibrary, SearchStats, distance_matrix, distances_to, top_k


@dataclass(frozen=True)
class Ranking:
    """Nearest documents of one query.

    Attributes
    ----------
    indices : (k,) int64
        Into the document list, nearest first.
    distances : (k,) float64
    stats : SearchStats
        How many full DTW computations the search needed.
    """

    indices: np.ndarray
    distances: np.ndarray
    stats: SearchStats


# Measured (docs/performance.md, "Top-k on HDM05" and "Library scale"): on short documents (HDM05 cuts, ~49
# frames at 30 Hz; even ~190 frames at 120 Hz) the lower bounds prune too little, and aligning every document
# 8 at a time in SIMD lanes beats the pruned search 1.4-2.5x; the pruned search wins from libraries of about a
# thousand long documents (200-2000 frames: 3.1x).  Both are exact.
PRUNED_MIN_DOCUMENTS = 1000
PRUNED_MIN_MEDIAN_FRAMES = 200


def choose_strategy(library: DtwLibrary) -> str:
    """``"pruned"`` or ``"exhaustive"``, whichever the measurements say is faster for ``library``."""
    if len(library.lengths) >= PRUNED_MIN_DOCUMENTS and np.median(library.lengths) >= PRUNED_MIN_MEDIAN_FRAMES:
        return "pruned"
    return "exhaustive"


def _exhaustive(query, library: DtwLibrary, k: int, band, normalization) -> Ranking:
    distances = np.asarray(distances_to(query, library, band=band, normalization=normalization), dtype=float)
    order = np.argsort(distances, kind="stable")[:k]  # ties to the smaller index, like top_k
    n = len(distances)
    stats = SearchStats(n_documents=n, pruned_by_query_envelope=0, pruned_by_document_envelope=0,
                        dtw_started=n, dtw_abandoned=0, bounds="none (every document aligned, SIMD lanes)")
    return Ranking(order, distances[order], stats)


def rank(query, documents, k: int = 10, *, band: int | None = None, normalization: str = "none",
         strategy: str = "auto") -> Ranking:
    """The ``k`` documents nearest to ``query``, exactly.

    Parameters
    ----------
    query : (n, d) array
    documents : DtwLibrary or sequence of (m_i, d) arrays
        A :class:`~app.core.dtw.DtwLibrary` (prepared once, e.g.
        ``FeatureCollection.dtw_library``) avoids validating and packing the
        documents for every query; the query is computed in its dtype.
    k : int
    band, normalization
        See the module docstring.
    strategy : {"auto", "pruned", "exhaustive"}
        ``"pruned"``: UCR-style lower bounds and early abandoning
        (:func:`~app.core.dtw.top_k`); ``"exhaustive"``: every document aligned
        in SIMD lanes, then sorted; ``"auto"``: :func:`choose_strategy`.  The
        ranking is the same either way (distances may differ in the last bits:
        the two kernels sum in different orders).
    """
    if strategy not in ("auto", "pruned", "exhaustive"):
        raise ValueError(f"strategy must be 'auto', 'pruned' or 'exhaustive', got {strategy!r}")
    if not isinstance(documents, DtwLibrary):
        documents = list(documents)
        if not documents:
            raise ValueError("the library holds no documents to rank")
        dtype = np.float32 if all(np.asarray(doc).dtype == np.float32 for doc in documents) else None
        # stay in the store's float32 (faster, one kernel compile)
        documents = DtwLibrary(documents, dtype)
    if strategy == "auto":
        strategy = choose_strategy(documents)
    if strategy == "exhaustive":
        return _exhaustive(query, documents, k, band, normalization)
    indices, distances, stats = top_k(query, documents, k, band=band, normalization=normalization)
    return Ranking(indices, distances, stats)


def all_distances(queries, documents, *, band: int | None = None, normalization: str = "none") -> np.ndarray:
    """(n_queries, n_documents) DTW distances on every core (float64 result)."""
    queries, documents = list(queries), list(documents)
    if all(np.asarray(x).dtype == np.float32 for x in documents):
        queries = [np.asarray(q, dtype=np.float32) for q in queries]
    return np.asarray(distance_matrix(queries, documents, band=band, normalization=normalization), dtype=float)
