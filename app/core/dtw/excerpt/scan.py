"""numba kernels of excerpt search: slope-limited subsequence DTW over long documents, dense and pruned.

Subsequence DTW (Mueller, *Information Retrieval for Music and Motion*, ch. 4)
with Sakoe and Chiba's slope constraint P = 1 / runs (:mod:`app.core.dtw.excerpt.rule`:
runs = 2 lets the n query frames match ceil(n/3) to 3n - 2 document frames, the
motion at a third to three times the query's tempo; runs = 1 half to twice).
Without a limit a query can match a handful of document frames (all its frames
on one still pose), which ranks near-empty excerpts first.  With ``G`` the best
path whose last step is diagonal, ``V_k``/``H_k`` those whose last k steps are
vertical/horizontal and ``E`` the best of all
(:func:`app.core.dtw.pair.reference.slope_accumulated` is the plain definition),
nothing in a row depends on the row's own ``E``, and ``H_k`` only on the row's
``G`` shifted by k columns, so eight columns are one SIMD step
(:mod:`app.core.dtw.excerpt.block`).  The cost per query frame of an end is its
``E`` (horizontal steps free) over ``n``; the normalised cost its weighted ``E``
over ``n + L`` (L the matched frames, from the carried start).

Documents are scanned block by block (8 frames), each block down its rows.
:func:`dense_scan` computes every cell: the brute force.  :func:`pruned_scan`
keeps a cell only while its value plus a lower bound of what the rest of any
path still pays stays within ``tau`` (UCR suite's cumulative bound) and skips
blocks where nothing is alive and no match can start below ``tau``; every cell
on an optimal path of a match with ``S[j] <= tau`` passes, so those ends and
their starts come out exactly, bit for bit (the bound:
:mod:`app.core.dtw.excerpt.bound`, boxes of 4 query frames against blocks; where it
leaves many blocks of a chunk startable, the finer one of
:mod:`app.core.dtw.excerpt.tail`, each query frame against 4 document frames).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.excerpt.block import WIDTH, block_rows_p1, block_rows_p2
from app.core.dtw.excerpt.bound import SPAN, shrink
from app.core.dtw.excerpt.clock import PROFILE_SLOTS, cycles
from app.core.dtw.excerpt.tail import (FINE_GROUP, chunk_bound, fine_buffers, fine_pays, fine_segment, point_boxes, row_bounds,
                                       start_bound)
from app.core.dtw.pair.kernels import FASTMATH
from app.core.dtw.pair.kernels import subsequence_last_row as last_row  # noqa: F401  classic subsequence DTW (SPRING)
from app.core.dtw.codegen.target import mul_add


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def cell_cost(q, i, y, j):
    """``||q[i] - y[j]||`` with the kernels' operations in their order (bit-identical to the block kernel)."""
    acc = q.dtype.type(0)
    for k in range(q.shape[1]):
        diff = q[i, k] - y[j, k]
        acc = mul_add(diff, diff, acc)
    return np.sqrt(acc)


def padded_transpose(y: np.ndarray) -> np.ndarray:
    """``y`` (m, d) as (d, stride) float64 with ``stride`` a multiple of 8 frames, zeros after frame m."""
    m, d = y.shape
    out = np.zeros((d, max(WIDTH, -(-m // WIDTH) * WIDTH)))
    out[:, :m] = y.T
    return out


@njit(nogil=True, cache=True, inline="always")
def block_rows(runs, ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start, mode):
    """:func:`app.core.dtw.excerpt.block.block_rows_p1` or ``_p2`` for ``runs`` 1 or 2."""
    if runs == 1:
        return block_rows_p1(ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start, mode)
    return block_rows_p2(ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start, mode)


@njit(nogil=True, cache=True)
def _emit(out_cost, out_start, j0, m, n, mode, thr, doc, cand, n_cand):
    """Append the block's ends with cost <= thr as rows (cost, doc, start, end); -1 when ``cand`` is full.

    ``mode`` 1: the cost is the weighted sum over ``n + L``; 2: the sum over ``n``.
    """
    for t in range(WIDTH):
        value = out_cost[t]
        if mode == 1 and value < np.inf:
            value = value / (n + j0 + t - out_start[t] + 1)
        elif mode == 2:
            value = value / n
        if j0 + t < m and value <= thr and value < np.inf:  # inf: no match ends here
            if n_cand >= cand.shape[0]:
                return -1
            cand[n_cand, 0] = value
            cand[n_cand, 1] = doc
            cand[n_cand, 2] = out_start[t]
            cand[n_cand, 3] = j0 + t
            n_cand += 1
    return n_cand


@njit(nogil=True, cache=True)
def dense_scan(q, ct, m, doc, cand, n_cand, runs=1, mode=0):
    """Every end of ``ct`` (d, stride) appended to ``cand`` (brute force); -1 when ``cand`` is too small.
    ``runs``, ``mode``: :class:`app.core.dtw.excerpt.rule.ExcerptRule`'s."""
    n = q.shape[0]
    last = np.full((runs + 1, n), np.inf)
    starts = np.zeros((runs + 1, n), dtype=np.int64)
    no_tail = np.zeros(n)
    out_cost = np.empty(WIDTH)
    out_start = np.empty(WIDTH, dtype=np.int64)
    for J in range((m + WIDTH - 1) // WIDTH):
        j0 = J * WIDTH
        block_rows(runs, ct, j0, m, q, 0, n, n, np.inf, no_tail, last, starts, out_cost, out_start, mode)
        n_cand = _emit(out_cost, out_start, j0, m, n, mode, np.inf, doc, cand, n_cand)
        if n_cand < 0:
            return -1
    return n_cand


@njit(nogil=True, cache=True)
def take_apart(cand, order, k, gap, taken):
    """Walk ``cand`` rows (cost, doc, start, end) in ``order``, taking each unless its frames come within ``gap``
    of one already taken from its document; fills ``taken`` (k,), returns how many (at most k)."""
    got = 0
    for idx in order:
        doc, start, end = cand[idx, 1], cand[idx, 2], cand[idx, 3]
        clash = False
        for t in range(got):
            other = taken[t]
            if cand[other, 1] == doc and cand[other, 2] - gap <= end and start - gap <= cand[other, 3]:
                clash = True
                break
        if not clash:
            taken[got] = idx
            got += 1
            if got == k:
                break
    return got


@njit(nogil=True, cache=True)
def separated_kth(cand, count, k, gap):
    """An upper bound of the final k-th cost from the candidates found so far (inf if it cannot tell yet).

    Takes candidates in ascending cost with at least ``gap`` frames between
    them and every one taken in the same document (``gap`` >= the longest
    possible match plus twice the merge gap, and a margin).  No match clashes
    with two of them, so the brute force's greedy takes, for each, it or a
    distinct cheaper one that blocks it: its k-th cost is at most the k-th
    taken here.  Valid before a document is finished.
    """
    taken = np.empty(k, dtype=np.int64)
    if take_apart(cand, np.argsort(cand[:count, 0]), k, gap, taken) == k:
        return cand[taken[k - 1], 0]
    return np.inf


@njit(nogil=True, cache=True)
def _compact(cand, count, thr):
    """Drop the candidates above ``thr``; returns the new count."""
    kept = 0
    for r in range(count):
        if cand[r, 0] <= thr:
            cand[kept] = cand[r]
            kept += 1
    return kept


#: Blocks between two updates of tau from the candidates found so far.
TAU_EVERY = 128
#: Blocks of the bound computed at once (its rows stay in L2); chunks overlap by n blocks.
CHUNK = 1024


@njit(nogil=True, cache=True)
def pruned_scan(q, ct, m, lo, hi, f_lo, f_hi, q_lo, q_hi, doc, k, tau, slack, cand, n_cand, stats, runs=1, mode=0,
                gap=0):
    """The ends of ``ct`` with cost <= ``tau[0]`` appended to ``cand``, exactly; -1 when ``cand`` is too small.

    ``lo``, ``hi``, ``f_lo``, ``f_hi``, ``q_lo``, ``q_hi``: :func:`~app.core.dtw.excerpt.bound.block_boxes`,
    :func:`~app.core.dtw.excerpt.tail.document_quarters`, :func:`~app.core.dtw.excerpt.bound.query_boxes`.
    ``tau`` (1,) falls during the scan to :func:`separated_kth` of the candidates (those above it are dropped from
    ``cand``).  ``stats`` (3,) int64 accumulates cells computed, blocks visited,
    blocks skipped; with :data:`~app.core.dtw.excerpt.clock.PROFILE_SLOTS` entries, also the cycles of its
    phases (:data:`~app.core.dtw.excerpt.clock.PHASES`); with ``PROFILE_SLOTS + 2 n``, also per query row the
    blocks computed (``stats[P:P + n]``) and those alive in their last column (``stats[P + n:]``).
    ``runs``, ``mode``: the rule; ``gap``: its merge gap.

    Per chunk of :data:`CHUNK` blocks the coarse bound is built; where it leaves many blocks startable
    (:func:`~app.core.dtw.excerpt.tail.chunk_bound`) the fine one is built lazily, from each block the coarse one
    lets a match start in over its run (:func:`~app.core.dtw.excerpt.tail.fine_segment`), not over blocks both
    skip; a block is pruned against the fine bound where it was built, else the coarse one (both lower bounds).

    Normalised costs are not monotone along a path, so the cells are pruned on the weighted sum against ``tau``
    times the largest ``n + L`` a match can have (a per-cell ``n + L`` from the carried start is not exact: the
    DP keeps one prefix per state; docs/performance.md, "Cells of the tempo-varied queries").
    """
    n = q.shape[0]
    nb = lo.shape[1] - SPAN  # the boxes carry SPAN columns of padding
    longest = (runs + 1) * (n - 1) + 1  # frames of the longest slope-limited match
    most = (1, n + longest, n)[mode]  # the largest divisor: raw sums within tau * most can still make it
    thr = tau[0] * (1.0 + slack)
    raw = tau[0] * most * (1.0 + slack)
    apart = longest + 2 * gap + 2
    chunk = min(CHUNK, nb)
    coarse = np.empty((n + 1, chunk + n + 2), dtype=np.float32)
    fine, low = fine_buffers(n, chunk)
    p_lo, p_hi = point_boxes(q, FINE_GROUP)
    scale = shrink(n, q.shape[1])
    after = np.empty(n)  # the bound after each row, for the block being scanned
    last = np.full((runs + 1, n), np.inf)
    starts = np.zeros((runs + 1, n), dtype=np.int64)
    out_cost = np.full(WIDTH, np.inf)
    out_start = np.empty(WIDTH, dtype=np.int64)
    lo_row, hi_row = n, -1  # rows alive in the column left of the block
    timed = stats.shape[0] >= PROFILE_SLOTS
    per_row = stats.shape[0] >= PROFILE_SLOTS + 2 * n
    seen = -1  # candidates at the last tau update
    allow = True  # the fine bound, while it pays in this document
    t0 = t1 = cycles() if timed else 0
    for J0 in range(0, nb, CHUNK):
        J1 = min(nb, J0 + CHUNK)
        if timed:
            t0 = cycles()
        use_fine, startable = chunk_bound(nb, J0, J1, lo, hi, q_lo, q_hi, raw, scale, coarse, allow)
        if timed:
            t1 = cycles()
            stats[3] += t1 - t0
        fine_startable = fine_end = 0  # the fine bound is filled for the chunk's blocks [segment start, fine_end)
        for J in range(J0, J1):
            col = J - J0
            can_start = coarse[0, col] <= raw
            if use_fine and can_start and col >= fine_end:
                if timed:
                    t0 = cycles()
                    stats[5] += t0 - t1
                fine_end = fine_segment(f_lo, f_hi, J0, J1, min(nb, J1 + n), col, raw, coarse, fine, p_lo, p_hi,
                                        low, scale)
                if timed:
                    t1 = cycles()
                    stats[4] += t1 - t0
            here = use_fine and col < fine_end
            can_start = can_start and start_bound(here, coarse, fine, col) <= raw
            fine_startable += can_start
            if hi_row < lo_row and not can_start:
                stats[2] += 1
                continue
            stats[1] += 1
            r0 = 0 if can_start else lo_row
            # a path descends at most runs + 1 rows per column: nothing below this row can come alive in the block
            reach = min(n, max(hi_row + 1, 1) + (runs + 1) * WIDTH + 2)
            row_bounds(here, coarse, fine, col, r0, reach, after)
            if timed:
                t0 = cycles()
                stats[5] += t0 - t1
            j0 = J * WIDTH
            out_cost[:] = np.inf
            stop = block_rows(runs, ct, j0, m, q, r0, reach, hi_row + 1, raw, after, last, starts, out_cost,
                              out_start, mode)
            stats[0] += (stop - r0) * WIDTH
            if timed:
                t1 = cycles()
                stats[6] += t1 - t0
            # the alive rows, from both ends of the computed ones (E is the least state: finite wherever any
            # is).  Nothing to reset: the kernel writes inf into pruned cells and stops no earlier than the row
            # after the left column's last alive one, so every row it did not compute holds inf already (it
            # was a pass over ~80 rows per block, 10 % of the scan)
            lo_row, hi_row = n, -1
            for i in range(r0, stop):
                if last[0, i] < np.inf:
                    lo_row = i
                    break
            for i in range(stop - 1, lo_row - 1, -1):
                if last[0, i] < np.inf:
                    hi_row = i
                    break
            if per_row:  # stats[P + i]: blocks computed at row i; stats[P + n + i]: alive in the last column
                for i in range(r0, stop):
                    stats[PROFILE_SLOTS + i] += 1
                    stats[PROFILE_SLOTS + n + i] += last[0, i] < np.inf
            if timed:
                t0 = cycles()
                stats[7] += t0 - t1
            if stop == n:
                n_cand = _emit(out_cost, out_start, j0, m, n, mode, thr, doc, cand, n_cand)
                if n_cand < 0:
                    return -1
            if timed:
                t1 = cycles()
                stats[8] += t1 - t0
            if (J + 1) % TAU_EVERY == 0 and n_cand >= k and n_cand != seen:  # new ends since the last look
                seen = n_cand
                bound = separated_kth(cand, n_cand, k, apart)
                if bound < tau[0]:
                    tau[0] = bound
                    thr = bound * (1.0 + slack)
                    raw = bound * most * (1.0 + slack)
                    n_cand = _compact(cand, n_cand, thr)
                    seen = n_cand
            if timed:
                t0 = cycles()
                stats[9] += t0 - t1
                t1 = t0  # the next block's bounds start here
        if use_fine:
            allow = fine_pays(startable, fine_startable)
    return n_cand
