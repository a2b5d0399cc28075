"""The plain reference implementation of DTW that the tests compare every kernel against.

Textbook full-matrix dynamic programming, no SIMD, no chunking, no fast-math
flags: ``D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))`` with
``c(i, j) = sqrt(sum_k (q[i, k] - y[j, k])**2)``, the squares summed from zero
in dimension order with :func:`app.core.dtw.codegen.target.mul_add` (the one rounding
rule of every kernel), in the input dtype.  ``min`` is exact, so any kernel
that sums in this order and adds the smallest predecessor once produces the
very same bits; the tests assert that with ``==``, on every CPU (a subprocess
test runs them under ``NUMBA_CPU_NAME=generic`` and an AVX2 target too).

Memory is O(n m): meant for tests and brute-force checks, not for search.
Ties between predecessors: diagonal, then vertical ``(i-1, j)``, then
horizontal ``(i, j-1)``, as in :func:`app.core.dtw.pair.kernels.backtrack`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.codegen.target import mul_add


@njit(cache=True)
def cost_matrix(q, y):
    """``c[i, j] = ||q[i] - y[j]||`` (n, m) for ``q`` (n, d) and ``y`` (m, d) of one dtype."""
    n, d = q.shape
    m = y.shape[0]
    c = np.empty((n, m), dtype=q.dtype)
    for i in range(n):
        for j in range(m):
            acc = q.dtype.type(0)
            for k in range(d):
                diff = q[i, k] - y[j, k]
                acc = mul_add(diff, diff, acc)
            c[i, j] = np.sqrt(acc)
    return c


@njit(cache=True)
def accumulated(c, a, b, free_start):
    """Accumulated cost ``D`` (n, m) of a cost matrix ``c``; ``inf`` outside the band ``[i - a, i + b]``.

    ``free_start``: subsequence DTW, ``D(0, j) = c(0, j)`` for every ``j``
    (the band is then ignored).
    """
    n, m = c.shape
    inf = c.dtype.type(np.inf)
    acc = np.full((n, m), inf, dtype=c.dtype)
    for i in range(n):
        for j in range(m):
            if not free_start and (j < i - a or j > i + b):
                continue
            if i == 0 and (j == 0 or free_start):
                acc[i, j] = c[i, j]
                continue
            diag = acc[i - 1, j - 1] if i > 0 and j > 0 else inf
            up = acc[i - 1, j] if i > 0 else inf
            left = acc[i, j - 1] if j > 0 else inf
            acc[i, j] = c[i, j] + min(diag, min(up, left))
    return acc


@njit(cache=True)
def backtrack(acc, j_end, free_start):
    """Path (L, 2) int64 from the first row to ``(n - 1, j_end)``; ties diagonal, vertical, horizontal."""
    n, m = acc.shape
    inf = np.inf
    path = np.empty((n + m, 2), dtype=np.int64)
    i, j = n - 1, j_end
    count = 0
    while True:
        path[count, 0] = i
        path[count, 1] = j
        count += 1
        if i == 0 and (j == 0 or free_start):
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


def _pair(query, document):
    q = np.ascontiguousarray(query)
    y = np.ascontiguousarray(document, dtype=q.dtype)
    if q.ndim == 1:
        q, y = q[:, None], y[:, None]
    return q, y


def _offsets(n, m, band):
    from app.core.dtw.pair.kernels import band_offsets
    return band_offsets(n, m, band)


def dtw_cost(query, document, band=None):
    """Accumulated cost ``D(n - 1, m - 1)`` in the inputs' dtype (numpy scalar)."""
    q, y = _pair(query, document)
    a, b = _offsets(len(q), len(y), band)
    return accumulated(cost_matrix(q, y), a, b, False)[-1, -1]


def dtw_path(query, document, band=None):
    """``(path, cost)``: the optimal warping path (L, 2) and ``D(n - 1, m - 1)``."""
    q, y = _pair(query, document)
    a, b = _offsets(len(q), len(y), band)
    acc = accumulated(cost_matrix(q, y), a, b, False)
    return backtrack(acc, len(y) - 1, False), acc[-1, -1]


def subsequence_row(query, document):
    """Last row of the subsequence-DTW matrix (m,): the cost of the best match of ``query`` ending at each frame."""
    q, y = _pair(query, document)
    return accumulated(cost_matrix(q, y), 0, 0, True)[-1]


def subsequence_match(query, document, end=None):
    """``(start, end, cost)`` of the best match ending at ``end`` (default: the best end, first of ties)."""
    q, y = _pair(query, document)
    acc = accumulated(cost_matrix(q, y), 0, 0, True)
    if end is None:
        end = int(np.argmin(acc[-1]))
    path = backtrack(acc, end, True)
    return int(path[0, 1]), int(end), acc[-1, end]


@njit(cache=True)
def slope_accumulated(c, runs=1, weighted=False, free_horizontal=False):
    """Slope-limited subsequence DTW of a cost matrix ``c`` (n, m): ``(E, choice)``, both (n, m).

    Sakoe and Chiba's slope constraint P = 1 / ``runs``: at most ``runs``
    horizontal or vertical steps in a row, each run after a diagonal step, so
    n query frames match ``ceil(n / (runs + 1))`` to ``(runs + 1)(n - 1) + 1``
    document frames (runs = 1: half to twice the query's tempo; 2: a third to
    three times).  ``weighted``: the symmetric weights, a cell entered
    diagonally and a match's first cell count twice, so a path's weights sum to
    n + L (L document frames); otherwise every cell counts once.
    ``free_horizontal``: a cell entered horizontally counts zero times, so every
    path pays exactly one cell per query frame (the weights sum to n).
    ``G`` is the best path to ``(i, j)`` whose last step is diagonal, ``V_k``/``H_k`` the
    best whose last ``k`` steps are vertical/horizontal (``V_0 = H_0 = G``), ``E`` the best of all:
    ``G(0, j) = E(0, j) = w c(0, j)`` (free start; w = 2 weighted, else 1),
    ``G(i, j) = c + [c +] E(i-1, j-1)`` (the bracket when weighted),
    ``V_k(i, j) = c + V_{k-1}(i-1, j)``, ``H_k(i, j) = c + H_{k-1}(i, j-1)``,
    ``E(i, j) = c + min([c +] E(i-1, j-1), V_0..V_{runs-1}(i-1, j), H_0..H_{runs-1}(i, j-1))``.
    ``choice`` is 0 (diagonal), ``k`` in 1..runs (the k-th vertical step in a row),
    ``runs + k`` (the k-th horizontal one) for ``E``, -1 in the first row; ties in that order.
    """
    n, m = c.shape
    inf = c.dtype.type(np.inf)
    big_e = np.full((n, m), inf, dtype=c.dtype)
    vert = np.full((runs, n, m), inf, dtype=c.dtype)  # vert[k]: last k steps vertical after a diagonal one
    horz = np.full((runs, n, m), inf, dtype=c.dtype)
    choice = np.full((n, m), -1, dtype=np.int8)
    for j in range(m):
        first = c[0, j] + c[0, j] if weighted else c[0, j]
        big_e[0, j] = vert[0, 0, j] = horz[0, 0, j] = first
    for i in range(1, n):
        for j in range(m):
            cc = c[i, j]
            diag = big_e[i - 1, j - 1] if j > 0 else inf
            if weighted:
                diag = diag + cc
            best, pick = diag, 0
            for k in range(runs):
                if vert[k, i - 1, j] < best:
                    best, pick = vert[k, i - 1, j], 1 + k
            total = cc + best
            for k in range(runs):
                left = horz[k, i, j - 1] if j > 0 else inf
                if free_horizontal and left < total:
                    total, pick = left, runs + 1 + k
                elif not free_horizontal and left < best:
                    best, pick = left, runs + 1 + k
                    total = cc + best
            vert[0, i, j] = horz[0, i, j] = cc + diag
            for k in range(1, runs):
                vert[k, i, j] = cc + vert[k - 1, i - 1, j]
                left = horz[k - 1, i, j - 1] if j > 0 else inf
                horz[k, i, j] = left if free_horizontal else cc + left
            big_e[i, j] = total
            choice[i, j] = pick
    return big_e, choice


@njit(cache=True)
def slope_backtrack(choice, j_end, runs=1):
    """Path (L, 2) int64 of the slope-limited match ending at ``(n - 1, j_end)``, first row first."""
    n, m = choice.shape
    path = np.empty((2 * (n + m), 2), dtype=np.int64)
    i, j = n - 1, j_end
    path[0, 0], path[0, 1] = i, j
    count = 1
    while i > 0:
        step = choice[i, j]
        if step > 0:  # a run of vertical or horizontal steps back to a cell entered diagonally
            for _ in range(step if step <= runs else step - runs):
                if step <= runs:
                    i -= 1
                else:
                    j -= 1
                path[count, 0], path[count, 1] = i, j
                count += 1
        if i > 0:
            i, j = i - 1, j - 1
            path[count, 0], path[count, 1] = i, j
            count += 1
    return path[:count][::-1].copy()


def slope_subsequence(query, document, runs=1, weighted=False, free_horizontal=False):
    """``(cost (m,), starts (m,))``: the best slope-limited match of ``query`` ending at each document frame.

    ``cost`` is ``E`` of the last row (the weighted sum when ``weighted``), ``starts`` -1 where no match ends.
    """
    q, y = _pair(query, document)
    cost, choice = slope_accumulated(cost_matrix(q, y), runs, weighted, free_horizontal)
    last = cost[-1].copy()
    starts = np.array([slope_backtrack(choice, j, runs)[0, 1] if np.isfinite(last[j]) else -1
                       for j in range(len(last))], dtype=np.int64)
    return last, starts


def slope_normalized(query, document, runs=1):
    """``(cost (m,), starts (m,))`` of the normalised cost: the weighted ``E`` of each end over ``n + L``."""
    last, starts = slope_subsequence(query, document, runs, True)
    n = len(np.atleast_1d(query))
    with np.errstate(invalid="ignore"):
        return last / (n + np.arange(len(last)) - starts + 1).astype(np.float64), starts


def slope_per_frame(query, document, runs=1):
    """``(cost (m,), starts (m,))`` of the cost per query frame: ``E`` with free horizontal steps over ``n``."""
    last, starts = slope_subsequence(query, document, runs, False, True)
    return last / len(np.atleast_1d(query)), starts
