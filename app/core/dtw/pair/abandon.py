"""Early-abandoning pair DTW with a lower bound of the rows still to come (UCR's cumulative LB_Keogh).

:func:`app.core.dtw.pair.kernels.pair_cost` abandons when a whole row of ``D``
exceeds the threshold.  The UCR suite abandons much earlier: every warping path
still has to cross the remaining rows, and row ``i`` costs at least ``r[i]``
(the distance of query frame ``i`` to the document's envelope over its band),
so once ``min_j D(i, j) + sum(r[i+1:])`` exceeds the threshold no path can
finish below it.  :func:`pair_cost_tail` is :func:`~app.core.dtw.pair.kernels.pair_cost`
with that test.  ``pair_cost`` now runs the wavefront kernel of
:mod:`app.core.dtw.pair.wave` (eight query rows in SIMD lanes), not these row
helpers, but both evaluate every cell with the same operations on the same
values, so a result that is not abandoned is still bit-for-bit the value of
``pair_cost`` (``tests/core/test_dtw.py`` and ``tests/core/test_dtw_search.py``
check it); only the abandoning test differs.
(A lanes version, eight candidates at a time with the test per lane, was
measured no faster on HDM05 or on 200-800-frame documents and was removed.)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.pair.kernels import FASTMATH, PAIR_CHUNK, _row_costs, _scan, _two_row_costs, _window

_ZERO = np.uint64(0)
_ONE = np.uint64(1)
_TWO = np.uint64(2)
_CHUNK = np.uint64(PAIR_CHUNK)


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def pair_cost_tail(q, ct, a, b, abandon, tail):
    """Accumulated DTW cost of ``q`` (n, d) against ``ct`` (d, m), or ``inf`` once hopeless.

    Parameters
    ----------
    q : (n, d) array
    ct : (d, m) array
        The document, transposed.
    a, b : int
        Band offsets (:func:`app.core.dtw.pair.kernels.band_offsets`).
    abandon : float
        Threshold on the accumulated cost; ``inf`` disables abandoning.
    tail : (n + 1,) float64
        ``tail[i]`` a lower bound of the cost of rows ``i..n-1`` of any path
        (``tail[n] = 0``; all zeros gives ``pair_cost``'s row test).
    """
    n = np.uint64(q.shape[0])
    m = np.uint64(ct.shape[1])
    a = np.uint64(a)
    b = np.uint64(b)
    inf = np.inf
    prev = np.full(m + _ONE, inf, dtype=q.dtype)  # index j + 1 holds column j
    cur = np.full(m + _ONE, inf, dtype=q.dtype)
    nxt = np.full(m + _ONE, inf, dtype=q.dtype)
    cost_a = np.empty(max(m, _CHUNK), dtype=q.dtype)
    cost_b = np.empty(_CHUNK, dtype=q.dtype)
    prev[0] = 0.0  # virtual D(-1, -1) = 0 starts the path at (0, 0)
    i = _ZERO
    while i < n:
        lo_a, hi_a = _window(i, a, b, m)
        cur[lo_a] = inf
        if i + _ONE == n:
            _row_costs(q, i, ct, lo_a, hi_a, cost_a)
            left, row_min = _scan(cost_a, _ZERO, prev, cur, lo_a, hi_a + _ONE, inf, inf)
            return cur[m] if row_min <= abandon else inf
        lo_b, hi_b = _window(i + _ONE, a, b, m)
        nxt[lo_b] = inf
        left_a = left_b = min_a = min_b = inf
        c0 = lo_a
        while c0 <= hi_b:
            c1 = min(c0 + _CHUNK, hi_b + _ONE)
            _two_row_costs(q, i, ct, c0, c1, cost_a, cost_b)
            left_a, min_a = _scan(cost_a, c0, prev, cur, c0, min(c1, hi_a + _ONE), left_a, min_a)
            left_b, min_b = _scan(cost_b, c0, cur, nxt, max(c0, lo_b), c1, left_b, min_b)
            c0 = c1
        if i == _ZERO:
            prev[0] = inf
        if min_a + tail[i + _ONE] > abandon or min_b + tail[i + _TWO] > abandon:
            return inf
        prev, cur, nxt = nxt, prev, cur
        i += _TWO
    return prev[m]
