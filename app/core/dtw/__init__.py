"""Dynamic time warping of feature sequences: the public entry points.

The distance is the classical DTW of the paper (Sect. 4, after Mueller's
book): for a query ``X`` (n, d) and a document ``Y`` (m, d),
``D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))`` with
``c(i, j) = ||X[i] - Y[j]||`` (Euclidean), and the distance is ``D(n-1, m-1)``.

``band`` is an optional Sakoe-Chiba radius in frames: row ``i`` may match
columns ``[i - band - max(0, n - m), i + band + max(0, m - n)]``, i.e. the band
is widened by the length difference so the end cell stays reachable (the rule
of dtaidistance, whose ``window`` equals ``band + 1``).

``normalization`` turns the accumulated cost into a ranking distance:

* ``"none"`` (default): the accumulated cost itself, the paper's classical DTW;
* ``"path_length"``: cost divided by the number of cells on the optimal
  (minimum-cost) warping path, an average cost per aligned frame pair;
* ``"n_plus_m"``: cost divided by ``n + m``, which does not depend on the path.

Sequences are float64 or float32 (float32 in, float32 arithmetic).  Faster
batch forms: :func:`app.core.dtw.batch.matrix.distance_matrix`, one query against a
library :func:`app.core.dtw.batch.library.distances_to` and exact top-k search
:func:`app.core.dtw.search.topk.top_k`, re-exported here; both take a
:class:`~app.core.dtw.batch.library.DtwLibrary` prepared once for many queries.
Excerpt search in long documents (the k best non-overlapping excerpts, by
subsequence DTW under a slope limit) is :mod:`app.core.dtw.excerpt.search`;
:func:`excerpt_warping_path` gives a hit's path through its excerpt.
"""

from __future__ import annotations

import numpy as np

from app.core.dtw.batch.library import DtwLibrary, distances_to
from app.core.dtw.batch.matrix import distance_matrix
from app.core.dtw.pair import kernels as _k
from app.core.dtw.pair import reference
from app.core.dtw.pair.inputs import as_sequence, check_band, check_normalization, common_dtype, divisor
from app.core.dtw.search.topk import SearchStats, top_k

__all__ = ["dtw_distance", "warping_path", "excerpt_warping_path", "subsequence_dtw", "distance_matrix",
           "distances_to", "reference", "top_k", "SearchStats", "DtwLibrary"]


def _prepare(query, document):
    dtype = common_dtype(query, document)
    q = as_sequence(query, dtype, "query")
    c = as_sequence(document, dtype, "document", q.shape[1])
    return q, c


def dtw_distance(query, document, band: int | None = None, normalization: str = "none") -> float:
    """DTW distance between two feature sequences.

    Parameters
    ----------
    query, document : array_like, (n, d) and (m, d)
        Feature sequences, one frame per row (1-D input means d = 1).
    band : int or None
        Sakoe-Chiba radius in frames (see the module docstring), None = unconstrained.
    normalization : {"none", "path_length", "n_plus_m"}
        See the module docstring; "none" is the paper's accumulated cost.

    Returns
    -------
    float
    """
    check_normalization(normalization)
    q, c = _prepare(query, document)
    a, b = _k.band_offsets(len(q), len(c), check_band(band))
    ct = np.ascontiguousarray(c.T)
    if normalization == "path_length":
        cost, length = _k.pair_cost_path_length(q, ct, a, b, np.inf)
        return float(cost) / length
    cost = _k.pair_cost(q, ct, a, b, np.inf)
    return float(cost) / divisor(normalization, len(q), len(c))


def warping_path(query, document, band: int | None = None) -> tuple[np.ndarray, float]:
    """Optimal warping path and its accumulated cost.

    Returns
    -------
    path : ndarray of int64, (L, 2)
        ``(i, j)`` cell indices from ``(0, 0)`` to ``(n-1, m-1)``; ties are
        broken diagonal first, then ``(i-1, j)``, then ``(i, j-1)``.
    cost : float
        ``D(n-1, m-1)``, equal to the sum of the cell costs along ``path``.
    """
    q, c = _prepare(query, document)
    a, b = _k.band_offsets(len(q), len(c), check_band(band))
    acc = _k.accumulated_matrix(q, np.ascontiguousarray(c.T), a, b)
    return _k.backtrack(acc), float(acc[-1, -1])


def excerpt_warping_path(query, excerpt, rule=None) -> tuple[np.ndarray, float]:
    """The path of a whole query through an excerpt of the excerpt search, under its rule, and its cost.

    The step rule of :mod:`app.core.dtw.excerpt.rule` (default: 1/3x to 3x,
    cost per query frame), from ``(0, 0)`` to ``(n - 1, L - 1)``.  For an excerpt
    ``document[start:end + 1]`` of a hit the path is the hit's own match and the
    cost its cost, bit for bit (every cell of the match lies inside the excerpt
    and the arithmetic is the kernels').

    Returns
    -------
    path : ndarray of int64, (P, 2)
    cost : float (inf when the excerpt is too short or too long for the query)
    """
    from app.core.dtw.excerpt.rule import ExcerptRule
    rule = ExcerptRule() if rule is None else rule
    q, c = _prepare(query, excerpt)
    cells = reference.cost_matrix(q, c)
    cells[0, 1:] = np.inf  # the match starts at the excerpt's first frame
    acc, choice = reference.slope_accumulated(cells, rule.runs, rule.weighted, rule.free_horizontal)
    if not np.isfinite(acc[-1, -1]):
        return np.empty((0, 2), dtype=np.int64), float("inf")
    cost = acc[-1, -1] / (1, len(q) + len(c), len(q))[rule.mode]
    return reference.slope_backtrack(choice, len(c) - 1, rule.runs), float(cost)


def subsequence_dtw(query, document) -> tuple[int, int, float]:
    """Best-matching excerpt of ``document`` for the whole ``query`` (subsequence DTW).

    Start and end in the document are free: the result minimises the
    accumulated cost ``dtw_distance(query, document[start:end + 1])`` over all
    ``start <= end``.

    Returns
    -------
    start, end : int
        Frame indices into ``document`` (inclusive).
    cost : float
        Accumulated cost of the match (no normalisation).
    """
    q, c = _prepare(query, document)
    start, end, cost = _k.subsequence_cost(q, np.ascontiguousarray(c.T))
    return int(start), int(end), float(cost)
