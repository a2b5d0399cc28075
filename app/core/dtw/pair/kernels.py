"""numba kernels for one pair of feature sequences: cost, path length, path, subsequence.

All kernels compute the classical DTW recurrence of the paper,
``D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))`` with ``c`` the
Euclidean distance between frame vectors, over the band
``j in [i - a, i + b]`` (``a``, ``b`` from :func:`band_offsets`).

Kernels are module-level ``@njit(nogil=True, cache=True)`` functions so a later
process loads them from numba's cache (a kernel built by a factory never hits
the cache).  They compile with :data:`FASTMATH`, the exact flags of
:mod:`app.core.dtw.codegen.target` (no ``nnan``/``ninf`` either: the recurrence relies on
``+inf`` sentinels), and square and sum through :func:`~app.core.dtw.codegen.target.mul_add`,
so every kernel rounds a cell cost the same way on any CPU.  Ties between predecessors are always broken in the order
diagonal, vertical ``(i-1, j)``, horizontal ``(i, j-1)``, so the path length
tracked by :func:`pair_cost_path_length` equals the length of the path that
:func:`backtrack` returns.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.codegen.cache import drop_stale_caches
from app.core.dtw.codegen.target import EXACT_FASTMATH, mul_add
from app.core.dtw.pair.wave import wave_pair_cost

drop_stale_caches()  # before any kernel below is loaded from the cache

#: LLVM fast-math flags of every exact kernel (nothing fused, reordered or approximated behind our back).
FASTMATH = EXACT_FASTMATH

#: Offset used for "no band": larger than any sequence length.
NO_BAND = 1 << 40


def band_offsets(n: int, m: int, band: int | None) -> tuple[int, int]:
    """Band offsets ``(a, b)``: row ``i`` may visit columns ``[i - a, i + b]``.

    Sakoe-Chiba radius ``band`` widened by the length difference so the end
    cell stays reachable (dtaidistance's rule; its ``window`` is ``band + 1``).
    ``band=None`` means no constraint.
    """
    if band is None:
        return NO_BAND, NO_BAND
    return band + max(0, n - m), band + max(0, m - n)


# Indices in the hot loops are uint64: with signed indices numba emits
# negative-index wrap-around selects that stop LLVM from vectorising (4-5x).
_ZERO = np.uint64(0)
_ONE = np.uint64(1)


@njit(nogil=True, cache=True)
def _window(i, a, b, m):
    """Columns ``[lo, hi]`` (uint64) of row ``i`` for band offsets ``a``, ``b`` (uint64)."""
    lo = i - a if i > a else _ZERO
    return lo, min(m - _ONE, i + b)


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def _row_costs(q, i, ct, lo, hi, cost):
    """``cost[j] = ||q[i] - ct[:, j]||`` for ``j in [lo, hi]``; vectorised across columns."""
    d = np.uint64(q.shape[1])
    end = hi + _ONE
    for j in range(lo, end):
        cost[j] = 0.0
    for k in range(d):
        qk = q[i, k]
        for j in range(lo, end):
            diff = qk - ct[k, j]
            cost[j] = mul_add(diff, diff, cost[j])
    for j in range(lo, end):
        cost[j] = np.sqrt(cost[j])


#: Columns per chunk of the row kernels (:func:`app.core.dtw.pair.abandon.pair_cost_tail`): two rows of costs stay in L1.
PAIR_CHUNK = 64


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def _two_row_costs(q, i, ct, c0, c1, cost_a, cost_b):
    """Costs of rows ``i`` and ``i + 1`` for columns ``[c0, c1)``, one pass over ``ct``.

    ``cost_a[j - c0]``, ``cost_b[j - c0]``; one loop per array where possible
    because LLVM does not vectorise a loop that writes two possibly aliasing arrays.
    """
    d = np.uint64(q.shape[1])
    width = c1 - c0
    for t in range(width):
        cost_a[t] = 0.0
    for t in range(width):
        cost_b[t] = 0.0
    for k in range(d):
        qa = q[i, k]
        qb = q[i + _ONE, k]
        row = ct[k]
        for t in range(width):
            x = row[c0 + t]
            da = qa - x
            db = qb - x
            cost_a[t] = mul_add(da, da, cost_a[t])
            cost_b[t] = mul_add(db, db, cost_b[t])
    for t in range(width):
        cost_a[t] = np.sqrt(cost_a[t])
    for t in range(width):
        cost_b[t] = np.sqrt(cost_b[t])


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def _scan(cost, c0, prev, cur, s0, s1, left, row_min):
    """``cur[j+1] = cost[j-c0] + min(prev[j], prev[j+1], left)`` for ``j in [s0, s1)``."""
    run = cur[s0]  # the left neighbour as stored: float32 stays float32 (``left`` may be float64 inf)
    for j in range(s0, s1):
        best = min(prev[j], prev[j + _ONE])  # off the dependency chain through ``run``
        run = cost[j - c0] + min(best, run)
        cur[j + _ONE] = run
        row_min = min(row_min, run)
    return run, row_min


@njit(nogil=True, cache=True)
def pair_cost(q, ct, a, b, abandon):
    """Accumulated DTW cost of ``q`` (n, d) against ``ct`` (d, m, the document transposed).

    Returns ``inf`` as soon as a whole row exceeds ``abandon`` (early
    abandoning: costs only grow along a path); pass ``inf`` to disable.
    Computed by the wavefront kernel (:mod:`app.core.dtw.pair.wave`): eight query
    rows in SIMD lanes, which breaks the row scan's dependent ``min``/``add``
    chain; bit-for-bit the values of the row helpers below (:func:`_two_row_costs`,
    :func:`_scan`), which :mod:`app.core.dtw.pair.abandon` uses.
    """
    return wave_pair_cost(q, ct, a, b, abandon)


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def pair_cost_path_length(q, ct, a, b, abandon):
    """Like :func:`pair_cost`, also returning the length of the optimal warping path."""
    n = np.uint64(q.shape[0])
    m = np.uint64(ct.shape[1])
    a = np.uint64(a)
    b = np.uint64(b)
    inf = np.inf
    prev = np.full(m + _ONE, inf, dtype=q.dtype)
    cur = np.full(m + _ONE, inf, dtype=q.dtype)
    plen_prev = np.zeros(m + _ONE, dtype=np.int64)
    plen_cur = np.zeros(m + _ONE, dtype=np.int64)
    cost = np.empty(m, dtype=q.dtype)
    prev[0] = 0.0
    for i in range(n):
        lo, hi = _window(i, a, b, m)
        _row_costs(q, i, ct, lo, hi, cost)
        cur[lo] = inf
        row_min = inf
        for j in range(lo, hi + _ONE):
            diag = prev[j]
            up = prev[j + _ONE]
            left = cur[j]
            if diag <= up and diag <= left:
                best, steps = diag, plen_prev[j]
            elif up <= left:
                best, steps = up, plen_prev[j + _ONE]
            else:
                best, steps = left, plen_cur[j]
            value = cost[j] + best
            cur[j + _ONE] = value
            plen_cur[j + _ONE] = steps + 1
            row_min = min(row_min, value)
        if i == _ZERO:
            prev[0] = inf
        if row_min > abandon:
            return inf, 0
        prev, cur = cur, prev
        plen_prev, plen_cur = plen_cur, plen_prev
    return prev[m], plen_prev[m]


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def accumulated_matrix(q, ct, a, b):
    """The full accumulated-cost matrix ``D`` (n, m); ``inf`` outside the band."""
    n = q.shape[0]
    m = ct.shape[1]
    inf = np.inf
    acc = np.full((n, m), inf, dtype=q.dtype)
    cost = np.empty(m, dtype=q.dtype)
    for i in range(n):
        lo, hi = _window(np.uint64(i), np.uint64(a), np.uint64(b), np.uint64(m))
        _row_costs(q, np.uint64(i), ct, lo, hi, cost)
        for j in range(int(lo), int(hi) + 1):
            if i == 0 and j == 0:
                acc[0, 0] = cost[0]
                continue
            diag = acc[i - 1, j - 1] if i > 0 and j > 0 else inf
            up = acc[i - 1, j] if i > 0 else inf
            left = acc[i, j - 1] if j > 0 else inf
            acc[i, j] = cost[j] + min(diag, up, left)
    return acc


@njit(nogil=True, cache=True)
def backtrack(acc):
    """Optimal warping path (L, 2) of int64 ``(i, j)`` pairs from ``(0, 0)`` to ``(n-1, m-1)``."""
    n, m = acc.shape
    inf = np.inf
    path = np.empty((n + m - 1, 2), dtype=np.int64)
    i, j = n - 1, m - 1
    count = 0
    while True:
        path[count, 0] = i
        path[count, 1] = j
        count += 1
        if i == 0 and j == 0:
            break
        diag = acc[i - 1, j - 1] if i > 0 and j > 0 else inf
        up = acc[i - 1, j] if i > 0 else inf
        left = acc[i, j - 1] if j > 0 else inf
        if diag <= up and diag <= left:
            i, j = i - 1, j - 1
        elif up <= left:
            i -= 1
        else:
            j -= 1
    return path[:count][::-1].copy()


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def subsequence_last_row(q, ct):
    """Last row of subsequence DTW of ``q`` (n, d) in ``ct`` (d, m, transposed).

    Start and end column are free (``D(0, j) = c(0, j)``); the start is carried
    along the optimal path.  Returns ``S`` (m,), the cost of the best match
    ending at each column, and ``starts`` (m,) int64, where that match begins.
    """
    n = q.shape[0]
    m = ct.shape[1]
    inf = np.inf
    prev = np.full(m + 1, inf, dtype=q.dtype)
    cur = np.full(m + 1, inf, dtype=q.dtype)
    start_prev = np.zeros(m + 1, dtype=np.int64)
    start_cur = np.zeros(m + 1, dtype=np.int64)
    cost = np.empty(m, dtype=q.dtype)
    for i in range(n):
        _row_costs(q, np.uint64(i), ct, _ZERO, np.uint64(m - 1), cost)
        cur[0] = inf
        for j in range(m):
            if i == 0:
                cur[j + 1] = cost[j]
                start_cur[j + 1] = j
                continue
            diag = prev[j]
            up = prev[j + 1]
            left = cur[j]
            if diag <= up and diag <= left:
                best, first = diag, start_prev[j]
            elif up <= left:
                best, first = up, start_prev[j + 1]
            else:
                best, first = left, start_cur[j]
            cur[j + 1] = cost[j] + best
            start_cur[j + 1] = first
        prev, cur = cur, prev
        start_prev, start_cur = start_cur, start_prev
    return prev[1:].copy(), start_prev[1:].copy()


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def subsequence_cost(q, ct):
    """Best match of ``q`` (n, d) anywhere in ``ct`` (d, m): ``(start, end, cost)``, the
    minimum of :func:`subsequence_last_row` (the first such end on ties)."""
    last, starts = subsequence_last_row(q, ct)
    end = 0
    for j in range(1, last.shape[0]):
        if last[j] < last[end]:
            end = j
    return starts[end], end, last[end]
