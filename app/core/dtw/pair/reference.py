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
def slope_accumulated(c):
    """Slope-limited subsequence DTW of a cost matrix ``c`` (n, m): ``(E, choice)``, both (n, m).

    A path takes at most one horizontal or vertical step between two diagonal
    ones (Sakoe and Chiba's slope constraint P = 1, unweighted), so a match of
    the n query frames spans between about n/2 and 2n document frames.
    ``D(i, j)`` is the best path to ``(i, j)`` whose last step is diagonal,
    ``E(i, j)`` the best of all: ``D(0, j) = E(0, j) = c(0, j)`` (free start),
    ``D(i, j) = c(i, j) + E(i-1, j-1)``,
    ``E(i, j) = c(i, j) + min(E(i-1, j-1), D(i-1, j), D(i, j-1))``.
    ``choice`` is 0 (diagonal), 1 (vertical), 2 (horizontal) for ``E``, 3 in the first row;
    ties in that order.
    """
    n, m = c.shape
    inf = c.dtype.type(np.inf)
    big_e = np.full((n, m), inf, dtype=c.dtype)
    big_d = np.full((n, m), inf, dtype=c.dtype)
    choice = np.full((n, m), 3, dtype=np.int8)
    for j in range(m):
        big_e[0, j] = c[0, j]
        big_d[0, j] = c[0, j]
    for i in range(1, n):
        for j in range(m):
            diag = big_e[i - 1, j - 1] if j > 0 else inf
            up = big_d[i - 1, j]
            big_d[i, j] = c[i, j] + diag
            left = big_d[i, j - 1] if j > 0 else inf
            if diag <= up and diag <= left:
                best, choice[i, j] = diag, 0
            elif up <= left:
                best, choice[i, j] = up, 1
            else:
                best, choice[i, j] = left, 2
            big_e[i, j] = c[i, j] + best
    return big_e, choice


@njit(cache=True)
def slope_backtrack(choice, j_end):
    """Path (L, 2) int64 of the slope-limited match ending at ``(n - 1, j_end)``, first row first."""
    n, m = choice.shape
    path = np.empty((2 * (n + m), 2), dtype=np.int64)
    i, j, diagonal_only = n - 1, j_end, False  # after a vertical or horizontal step the cell was reached diagonally
    count = 0
    while True:
        path[count, 0], path[count, 1] = i, j
        count += 1
        if i == 0:
            break
        step = 0 if diagonal_only else choice[i, j]
        diagonal_only = step != 0
        if step == 0:
            i, j = i - 1, j - 1
        elif step == 1:
            i -= 1
        else:
            j -= 1
    return path[:count][::-1].copy()


def slope_subsequence(query, document):
    """``(cost (m,), starts (m,))``: the best slope-limited match of ``query`` ending at each document frame."""
    q, y = _pair(query, document)
    cost, choice = slope_accumulated(cost_matrix(q, y))
    last = cost[-1].copy()
    starts = np.array([slope_backtrack(choice, j)[0, 1] if np.isfinite(last[j]) else -1
                       for j in range(len(last))], dtype=np.int64)
    return last, starts
