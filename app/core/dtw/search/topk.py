"""Exact top-k DTW retrieval with lower bounds and early abandoning (UCR-suite style).

The whole search runs in one numba function, :func:`search`, over a
:class:`~app.core.dtw.batch.library.DtwLibrary` (a list of arrays is prepared into
one first):

1. For every document the first bound, O((n + m) d): the larger of LB_Kim
   (first + last cell) and LB_Keogh of the document frames against the
   query's envelope (window min/max from sparse tables of the query, built
   once per query), plus the extra cells a path of at least ``max(n, m)``
   cells must cross.
2. Documents are visited in ascending first bound; the search stops at the
   first bound above the current k-th best distance (all later ones are
   larger).  A visited document next gets LB_Keogh of the query frames
   against its envelope (its whole-sequence box without a band, block
   extrema with one) and is skipped when that exceeds the k-th best.
   (Computing this second bound for every document up front, to sort by the
   larger of the two, took 15-40 % longer per query on libraries of 10^4-10^5
   documents of 20-60 frames and pruned no more:
   ``benchmarks/bench_library_scale.py``.)
3. DTW abandons as soon as the best partial cost of a row plus the
   document-envelope terms of the rows still to come exceeds the k-th best
   (:mod:`app.core.dtw.pair.abandon`).

The result equals the brute-force ranking by the pair kernel
(:func:`app.core.dtw.dtw_distance`: the same arithmetic, bit for bit), ties
broken by the smaller document index.  Bounds are compared with a relative
slack (1e-9 in float64, 1e-5 in float32, plus 2 (n + m) machine epsilons) so
that rounding in a bound can never prune a document the brute force would
keep.  Normalised distances: ``n_plus_m`` divides bounds and costs by the same
known ``n + m``; ``path_length`` divides bounds and the abandoning threshold by
``n + m - 1``, the longest possible path, which keeps them valid (but looser).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from app.core.dtw.batch.library import DtwLibrary
from app.core.dtw.pair import kernels as _k
from app.core.dtw.pair.abandon import pair_cost_tail
from app.core.dtw.pair.inputs import NORMALIZATIONS, check_band, check_normalization, common_dtype
from app.core.dtw.search import bounds as _lb

#: Relative slack on every bound comparison, per dtype (a few hundred ulps of a sum).
_SLACK = {np.dtype(np.float64): 1e-9, np.dtype(np.float32): 1e-5}

_PATH_LENGTH, _N_PLUS_M = (NORMALIZATIONS.index(x) for x in ("path_length", "n_plus_m"))


@dataclass(frozen=True)
class SearchStats:
    """What the search did: how many documents each stage removed.

    Attributes
    ----------
    n_documents : int
    pruned_by_query_envelope : int
        Never visited: the first bound (LB_Kim or LB_Keogh with the query
        envelope) was above the k-th best.
    pruned_by_document_envelope : int
        Visited, then ruled out by LB_Keogh with the document envelope.
    dtw_started, dtw_abandoned : int
        DTW computations begun, and those stopped early.
    bounds : str
        Which bounds were used and how they were made valid for the normalisation.
    """

    n_documents: int
    pruned_by_query_envelope: int
    pruned_by_document_envelope: int
    dtw_started: int
    dtw_abandoned: int
    bounds: str

    @property
    def dtw_completed(self) -> int:
        """Full DTW computations."""
        return self.dtw_started - self.dtw_abandoned


def _describe(normalization: str, band) -> str:
    envelope = "band" if band is not None else "whole-sequence (no band)"
    text = (f"LB_Kim + LB_Keogh with {envelope} envelopes of query and document; "
            "DTW abandoned on partial cost + document-envelope bound of the remaining rows")
    if normalization == "path_length":
        text += "; bounds divided by n + m - 1, the longest path, to stay valid for cost / path length"
    elif normalization == "n_plus_m":
        text += "; bounds divided by n + m like the costs"
    return text


@njit(nogil=True, cache=True)
def _bound_divisor(norm, n, m):
    if norm == _N_PLUS_M:
        return float(n + m)
    if norm == _PATH_LENGTH:
        return float(n + m - 1)
    return 1.0


@njit(nogil=True, cache=True)
def _band_offsets(band, n, m):
    if band < 0:
        return _k.NO_BAND, _k.NO_BAND
    return band + max(0, n - m), band + max(0, m - n)


@njit(nogil=True, cache=True)
def _insert(best_dist, best_idx, count, k, dist, idx):
    """Insert ``(dist, idx)`` into the sorted best list if it belongs there; returns the new count."""
    if count == k and (dist > best_dist[k - 1] or (dist == best_dist[k - 1] and idx > best_idx[k - 1])):
        return count
    pos = count if count < k else k - 1
    while pos > 0 and (best_dist[pos - 1] > dist or (best_dist[pos - 1] == dist and best_idx[pos - 1] > idx)):
        best_dist[pos] = best_dist[pos - 1]
        best_idx[pos] = best_idx[pos - 1]
        pos -= 1
    best_dist[pos] = dist
    best_idx[pos] = idx
    return min(count + 1, k)


@njit(nogil=True, cache=True)
def search(q, flat, transposed, offsets, boxes, band, norm, slack, best_dist, best_idx, counts):
    """The exact top-k search of ``q`` (n, d) over a prepared library (see the module docstring).

    ``flat``, ``transposed``, ``offsets``, ``boxes`` as in :class:`DtwLibrary`;
    ``band < 0`` = no band; ``norm`` the index into ``NORMALIZATIONS``.
    Writes the ``k = len(best_dist)`` nearest (distance float64, index)
    sorted, and ``counts`` = (visited, visited but ruled out by the document
    envelope, DTW started, DTW abandoned).
    """
    n, d = q.shape
    n_docs = offsets.shape[0] - 1
    k = best_dist.shape[0]
    tmin, tmax, log2 = _lb.range_tables(q)
    max_m = 1
    for doc in range(n_docs):
        max_m = max(max_m, offsets[doc + 1] - offsets[doc])
    rows = np.empty(n)
    tail = np.zeros(n + 1)
    scratch = np.empty((4, max_m, d), dtype=flat.dtype)
    first = np.empty(n_docs)
    for doc in range(n_docs):  # the cheaper bound for every document: it orders the visits
        c = flat[offsets[doc] : offsets[doc + 1]]
        m = c.shape[0]
        a, b = _band_offsets(band, n, m)
        first[doc] = max(_lb.lb_kim(q, c), _lb.column_bound(c, tmin, tmax, log2, a, b)) / _bound_divisor(norm, n, m)
    order = np.argsort(first)
    count = visited = pruned = abandoned = 0
    kth = np.inf
    for doc in order:
        if first[doc] * (1 - slack) > kth:
            break  # every later first bound is larger
        visited += 1
        m = offsets[doc + 1] - offsets[doc]
        c = flat[offsets[doc] : offsets[doc + 1]]
        a, b = _band_offsets(band, n, m)
        scale = _bound_divisor(norm, n, m)
        # the document-envelope bound, only for documents the first bound could not rule out; its
        # per-row terms are also the abandoning tail of the DTW
        row = _lb.document_row_bounds(q, c, boxes[doc], a, b, band, scratch, rows, tail)
        if row / scale * (1 - slack) > kth:
            pruned += 1
            continue
        ct = transposed[d * offsets[doc] : d * offsets[doc + 1]].reshape((d, m))
        threshold = kth * scale * (1 + slack)
        if norm == _PATH_LENGTH:
            cost, length = _k.pair_cost_path_length(q, ct, a, b, threshold)
            dist = np.float64(cost) / length if np.isfinite(cost) else np.inf
        else:
            dist = np.float64(pair_cost_tail(q, ct, a, b, threshold, tail)) / scale
        if not np.isfinite(dist):
            abandoned += 1
            continue
        count = _insert(best_dist, best_idx, count, k, dist, doc)
        if count == k:
            kth = best_dist[k - 1]
    counts[0], counts[1], counts[2], counts[3] = visited, pruned, visited - pruned, abandoned


def top_k(query, documents, k: int, band: int | None = None, normalization: str = "none"):
    """The ``k`` documents nearest to ``query`` under DTW, exactly as a brute-force ranking.

    Parameters
    ----------
    query : array_like, (n, d)
    documents : DtwLibrary or sequence of array_like, each (m_i, d)
        A :class:`~app.core.dtw.batch.library.DtwLibrary` is searched as it is (the
        query is cast to its dtype); a sequence is prepared first, in float32
        when the query and every document are float32, else float64.
    k : int
        How many; clipped to the number of documents.
    band, normalization
        As in :func:`app.core.dtw.dtw_distance`.

    Returns
    -------
    indices : ndarray of int64, (k,)
        Document indices, nearest first (ties: smaller index first).
    distances : ndarray of float64, (k,)
    stats : SearchStats
    """
    check_normalization(normalization)
    band = check_band(band)
    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    if not isinstance(documents, DtwLibrary):
        documents = list(documents)
        if not documents:
            raise ValueError("documents is empty")
        documents = DtwLibrary(documents, common_dtype(query, *documents))
    lib = documents
    q = lib.query(query)
    k = min(k, len(lib))
    slack = _SLACK[lib.dtype] + 2 * (len(q) + lib.max_length) * float(np.finfo(lib.dtype).eps)
    best_dist = np.full(k, np.inf)
    best_idx = np.full(k, -1, dtype=np.int64)
    counts = np.zeros(4, dtype=np.int64)
    search(q, lib.flat, lib.transposed, lib.offsets, lib.boxes, -1 if band is None else band,
           NORMALIZATIONS.index(normalization), slack, best_dist, best_idx, counts)
    visited, pruned, started, abandoned = (int(x) for x in counts)
    stats = SearchStats(len(lib), len(lib) - visited, pruned, started, abandoned,
                        _describe(normalization, band))
    return best_idx, best_dist, stats
