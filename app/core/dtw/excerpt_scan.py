"""numba kernels of excerpt search: subsequence DTW over long documents, brute force and pruned.

Subsequence DTW (Mueller, *Information Retrieval for Music and Motion*, ch. 4):
``D(0, j) = c(0, j)`` (a match may start at any frame), then the classical
recurrence; ``S[j] = D(n - 1, j)`` is the cost of the best match of the whole
query ending at frame ``j``, and its start is carried along the optimal path
(ties: diagonal, vertical, horizontal, as everywhere in :mod:`app.core.dtw`).

:func:`last_row` computes ``S`` and the starts of every end: the brute force.
:func:`pruned_scan` computes the same DP column by column but keeps a cell
only while ``D(i, j) + tail(i + 1) <= tau``, where ``tail`` is a lower bound of
what the rest of any path must still pay (UCR suite's cumulative bound, here on
a streaming document envelope).  Every cell on an optimal path of a match with
``S[j] <= tau`` passes that test, so those ends come out exactly, bit for bit
(the cell costs use the same operations in the same order as the row kernel).

The tail bound comes from :func:`coarse_tails`: document frames in blocks of
``block`` frames, each block's per-dimension min/max box (a streaming
document envelope, as in the UCR suite's LB_Keogh), every query frame's
distance to each box (a lower bound of every cell of that row in the block),
and subsequence DTW run backwards on that coarse grid: what any path from a
cell onwards must still pay, whatever its length.  A block where nothing is
alive and no match can start below ``tau`` (LB_Kim-like: its first coarse
row already exceeds it) is skipped whole.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.kernels import FASTMATH
from app.core.dtw.kernels import subsequence_last_row as last_row  # the brute force: one DP for both
from app.core.dtw.target import mul_add

_BOUND_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}  # bounds are compared with a slack


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def cell_cost(q, i, y, j):
    """``||q[i] - y[j]||`` with the kernels' operations in their order (bit-identical to ``_row_costs``)."""
    acc = q.dtype.type(0)
    for k in range(q.shape[1]):
        diff = q[i, k] - y[j, k]
        acc = mul_add(diff, diff, acc)
    return np.sqrt(acc)


@njit(nogil=True, cache=True, fastmath=_BOUND_FASTMATH)
def coarse_tails(q, y, block):
    """Lower bounds of the rest of a match, from subsequence DTW on a coarse grid of lower-bound costs.

    Document frames are grouped in blocks of ``block`` frames; ``low[i, J]``
    is the distance of query frame ``i`` to block ``J``'s min/max box (the
    streaming document envelope), a lower bound of every cell of row ``i`` in
    the block.  A fine path visits the coarse cells ``(i, J)`` along a
    monotone coarse path, each at least once, so the reverse coarse DP
    ``R(i, J) = low[i, J] + min(R(i+1, J), R(i+1, J+1), R(i, J+1))`` (free
    end in the last row) bounds what any path from a cell of ``(i, J)`` on pays.

    Returns ``tails`` (n, n_blocks): the bound of what follows a cell of row
    ``i`` in block ``J`` (the smallest coarse successor; 0 in the last row),
    and ``starts`` (n_blocks,): ``R(0, J)``, the bound of any match starting in ``J``.
    """
    n, d = q.shape
    m = y.shape[0]
    nb = (m + block - 1) // block
    lower = np.empty((d, nb))
    upper = np.empty((d, nb))
    for J in range(nb):
        j0 = J * block
        j1 = min(m, j0 + block)
        for k in range(d):
            a = b = y[j0, k]
            for j in range(j0 + 1, j1):
                a = min(a, y[j, k])
                b = max(b, y[j, k])
            lower[k, J] = a
            upper[k, J] = b
    low = np.empty((n, nb))
    for i in range(n):
        row = low[i]
        row[:] = 0.0
        for k in range(d):
            x = q[i, k]
            lo_k = lower[k]
            up_k = upper[k]
            for J in range(nb):  # along the document's blocks: long, contiguous, vectorised
                e = min(max(x, lo_k[J]), up_k[J]) - x  # to the nearest point of the box
                row[J] += e * e
        for J in range(nb):
            row[J] = np.sqrt(row[J])
    rev = np.empty((n, nb + 1))  # a column of inf past the last block: no range tests in the loop
    rev[:, nb] = np.inf
    tails = np.zeros((n, nb))
    rev[n - 1, :nb] = low[n - 1]  # the match may end in any block
    for i in range(n - 2, -1, -1):
        here = rev[i]
        below = rev[i + 1]
        tail = tails[i]
        cost = low[i]
        for J in range(nb - 1, -1, -1):
            tail[J] = min(below[J], min(below[J + 1], here[J + 1]))
            here[J] = cost[J] + tail[J]
    return tails, rev[0, :nb].copy()


@njit(nogil=True, cache=True)
def pruned_scan(q, y, doc, block, tau, slack, cand, n_cand, stats):
    """The pruned subsequence DTW of ``q`` (n, d) in ``y`` (m, d); appends ends with ``S[j] <= tau``.

    ``cand`` (capacity, 4) float64 rows ``(cost, doc, start, end)`` from row
    ``n_cand``; returns the new count, or ``-1`` when the buffer is full (the
    caller grows it and calls again).  ``stats`` (3,) int64 accumulates cells
    computed, columns visited, blocks skipped.
    """
    n, d = q.shape
    m = y.shape[0]
    inf = np.inf
    thr = tau * (1.0 + slack)
    tails, starts = coarse_tails(q, y, block)
    prev = np.full(n, inf, dtype=q.dtype)
    cur = np.full(n, inf, dtype=q.dtype)
    sp = np.zeros(n, dtype=np.int64)
    sc = np.zeros(n, dtype=np.int64)
    lo, hi = 0, -1  # alive rows of the previous column
    for J in range(starts.shape[0]):
        b0 = J * block
        b1 = min(m, b0 + block)
        if hi < lo and starts[J] > thr:  # nothing alive and no match can start in this block
            stats[2] += 1
            continue
        tail = tails[:, J]
        for j in range(b0, b1):
            stats[1] += 1
            new_lo, new_hi = n, -1
            c0 = cell_cost(q, 0, y, j)
            stats[0] += 1
            if c0 + tail[0] <= thr:
                cur[0] = c0
                sc[0] = j
                new_lo = new_hi = 0
            else:
                cur[0] = inf
            i = 1
            chain = cur[0]  # the row above in this column (inf when not computed)
            if new_hi < 0:
                i = max(1, lo)
                if i > 1:
                    chain = inf
            while i < n:
                diag = prev[i - 1] if lo <= i - 1 <= hi else inf
                left = prev[i] if lo <= i <= hi else inf
                up = chain
                if diag == inf and left == inf and up == inf:
                    if i > hi + 1:
                        break  # below the previous column's alive rows and the chain here is dead
                    cur[i] = inf
                    chain = inf
                    i += 1
                    continue
                if diag <= up and diag <= left:
                    best, first = diag, sp[i - 1]
                elif up <= left:
                    best, first = up, sc[i - 1]
                else:
                    best, first = left, sp[i]
                value = cell_cost(q, i, y, j) + best
                stats[0] += 1
                if value + tail[i] <= thr:
                    cur[i] = value
                    sc[i] = first
                    if new_hi < 0:
                        new_lo = i
                    new_hi = i
                else:
                    cur[i] = inf
                chain = cur[i]
                i += 1
            if new_hi == n - 1:
                if n_cand >= cand.shape[0]:
                    return -1
                cand[n_cand, 0] = cur[n - 1]
                cand[n_cand, 1] = doc
                cand[n_cand, 2] = sc[n - 1]
                cand[n_cand, 3] = j
                n_cand += 1
            prev, cur = cur, prev
            sp, sc = sc, sp
            lo, hi = new_lo, new_hi
        if hi < lo:
            lo, hi = 0, -1
    return n_cand
