"""The pruned scan's lower bound of the rest of a path: each query frame against boxes of four document frames.

Under the slope constraint every row of a path is entered once (diagonally or
vertically; horizontal steps add cells of the same row), and the entry cell of
row ``i + 1`` lies 0 to ``runs + 1 <= 3`` columns right of row ``i``'s.  So
:func:`app.core.dtw.excerpt.bound.tails` (``R(i, h) = low(i, h) + min(R(i + 1, h),
R(i + 1, h + 1))``, what rows ``i .. n - 1`` of a path entering row ``i`` in
column group ``h`` still pay) holds for groups of any width of at least 3
frames, and of any number of query frames per box.  The coarse bound of
:mod:`app.core.dtw.excerpt.bound` boxes four query frames against the eight
frames of a block; here a query frame (a box of one point) meets the min/max box
of a quarter (:data:`QUARTER` = 4 document frames), twice tighter on each side
(the UCR suite's LB_Keogh envelope, one query frame at a time).  Measured on the
30 h archive with the final threshold given, the tempo-varied HDM05 queries keep
6 % of the brute force's cells instead of 37-41 % (docs/performance.md).  It costs
``n`` box distances per quarter (a quarter of the cells' multiply-adds, in
float32 on 16 lanes), so it is built only from the blocks the coarse bound lets
a match start in (:func:`fine_segment`), from quarter boxes made once with the
documents (:func:`document_quarters`), rounded outwards like the coarse ones
(:func:`app.core.dtw.excerpt.bound.outward32`, :func:`~app.core.dtw.excerpt.bound.shrink`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.excerpt.block import WIDTH
from app.core.dtw.excerpt.bound import BOUND_FASTMATH, SPAN, box_distances, tails

#: Document frames per column of the bound: more than the 3 columns a row's entry moves.
QUARTER = 4
_DOWN = 1.0 - 2.0 ** -21  # float32 keeps 24 bits: a value moved by 2**-21 of itself rounds to its own side
_UP = 1.0 + 2.0 ** -21
_TINY = 1e-30  # above float32's denormal spacing (1.4e-45): zero and denormals round to their side too


@njit(nogil=True, cache=True, inline="always")
def below32(x):
    """A float32 at most ``x`` (float64)."""
    return np.float32(x * (_DOWN if x > 0 else _UP) - _TINY)


@njit(nogil=True, cache=True, inline="always")
def above32(x):
    """A float32 at least ``x`` (float64)."""
    return np.float32(x * (_UP if x > 0 else _DOWN) + _TINY)


@njit(nogil=True, cache=True)
def point_boxes(q, group=1):
    """Float32 boxes around each ``group`` query frames: ``(lo, hi)`` (ceil(n / group), d), ``lo <= q <= hi``."""
    n, d = q.shape
    groups = -(-n // group)
    lo = np.empty((groups, d), dtype=np.float32)
    hi = np.empty((groups, d), dtype=np.float32)
    for g in range(groups):
        for k in range(d):
            small, large = np.inf, -np.inf
            for i in range(g * group, min(n, (g + 1) * group)):
                small = min(small, q[i, k])
                large = max(large, q[i, k])
            lo[g, k] = below32(small)
            hi[g, k] = above32(large)
    return lo, hi


@njit(nogil=True, cache=True)
def quarter_boxes(ct, m, f0, f1, lo, hi):
    """Min/max float32 boxes, rounded outwards, of the quarters of document frames ``[f0, f1)``.

    ``ct``: the padded, transposed document (d, stride >= f1); ``lo``, ``hi``
    (d, >= H + SPAN) float32 with ``H = (f1 - f0) / 4`` (``f0`` a multiple of 4):
    column ``h`` the quarter of frames ``f0 + 4h ..``, only frames ``< m`` (a quarter with none is the empty
    box, at infinite distance); the SPAN columns after ``H`` are padding read by the vector loop.
    """
    d = ct.shape[0]
    quarters = -(-(f1 - f0) // QUARTER)
    full = max(0, min(quarters, (m - f0) // QUARTER))  # quarters of document frames only
    for k in range(d):
        row = ct[k]
        for h in range(full):  # no branch: the loop vectorises
            a = f0 + h * QUARTER
            lo[k, h] = below32(min(min(row[a], row[a + 1]), min(row[a + 2], row[a + 3])))
            hi[k, h] = above32(max(max(row[a], row[a + 1]), max(row[a + 2], row[a + 3])))
        for h in range(full, quarters):
            a = f0 + h * QUARTER
            small, large = np.inf, -np.inf
            for t in range(a, min(a + QUARTER, m)):  # padding frames are never matched: not in the box
                small = min(small, row[t])
                large = max(large, row[t])
            lo[k, h] = below32(small) if small < np.inf else np.float32(np.inf)
            hi[k, h] = above32(large) if large > -np.inf else np.float32(-np.inf)
        lo[k, quarters:quarters + SPAN] = 0.0
        hi[k, quarters:quarters + SPAN] = 0.0
    return quarters


#: Query frames per box of the fine bound.
FINE_GROUP = 1
#: The fine bound is computed for a chunk when more than 1 / FINE_SHARE of its blocks can start a match under
#: the coarse one (below that the coarse bound already prunes nearly everything, and the fine costs more).
FINE_SHARE = 4
#: ... and kept for a document's next chunks while it leaves startable fewer than (FINE_KEEPS - 1) / FINE_KEEPS of
#: the blocks the coarse one did.
FINE_KEEPS = 8


@njit(nogil=True, cache=True)
def chunk_bound(nb, J0, J1, lo, hi, q_lo, q_hi, raw, scale, coarse, allow=True):
    """The coarse bound of blocks ``[J0, J1)`` into ``coarse`` (:func:`~app.core.dtw.excerpt.bound.tails`), and
    whether the fine one is to be used in the chunk: ``allow`` and the coarse one leaves more than
    1 / :data:`FINE_SHARE` of the blocks startable under ``raw``.

    Returns that and how many blocks the coarse bound leaves startable.  ``coarse``: float32
    (n + 1, >= J1 - J0 + n + 1); each chunk overlaps the next by ``n`` blocks, so it is exact on ``[J0, J1)``.
    The fine bound is built later, only where the scan asks (:func:`fine_segment`).
    """
    n = coarse.shape[0] - 1
    tails(n, q_lo, q_hi, lo, hi, J0, min(nb, J1 + n), coarse, scale)
    startable = 0
    for col in range(J1 - J0):
        if coarse[0, col] <= raw:
            startable += 1
    return allow and startable * FINE_SHARE > J1 - J0, startable


#: A fine segment spans startable blocks (under the coarse bound) up to this many blocks apart: a new segment
#: costs its margin again.
FINE_MERGE = 8
#: Quarters computed past a segment's last startable block; the coarse bound's column ends them.
FINE_MARGIN = 32


def document_quarters(ct: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The quarter boxes (:func:`quarter_boxes`) of a whole padded document: ``(lo, hi)`` float32
    (d, stride / 4 + SPAN), query-independent, so made once with the documents
    (:class:`app.core.dtw.excerpt.search.ExcerptDocuments`), not per query and chunk."""
    quarters = ct.shape[1] // QUARTER
    lo = np.empty((ct.shape[0], quarters + SPAN), dtype=np.float32)
    hi = np.empty_like(lo)
    quarter_boxes(ct, m, 0, ct.shape[1], lo, hi)
    return lo, hi


@njit(nogil=True, cache=True)
def fine_buffers(n, chunk):
    """The arrays :func:`fine_segment` fills for chunks of ``chunk`` blocks: ``fine``, ``low`` (float32, see
    there)."""
    width = 2 * (chunk + n)
    return np.empty((n + 1, width + 2), dtype=np.float32), np.empty((n, width + SPAN), dtype=np.float32)


@njit(nogil=True, cache=True, fastmath=BOUND_FASTMATH)
def _recurrence(fine, low, n, h0, width):
    for i in range(n - 1, -1, -1):
        here = fine[i, h0:h0 + width]
        below = fine[i + 1, h0:h0 + width + 1]
        cost = low[i // FINE_GROUP]
        for h in range(width):
            here[h] = cost[h] + min(below[h], below[h + 1])


@njit(nogil=True, cache=True)
def fine_segment(f_lo, f_hi, J0, J1, end, col, raw, coarse, fine, p_lo, p_hi, low, scale):
    """The fine bound from chunk block ``col`` (startable under the coarse one) over the run of startable blocks
    after it; returns the chunk block where it stops being filled (it is a lower bound on the blocks before).

    Blocks ``[J0, end)`` hold the chunk and its overlap.  The run spans startable blocks up to
    :data:`FINE_MERGE` apart and :data:`FINE_MARGIN` quarters more; the recurrence then takes the coarse bound
    of the block at its right edge as what the rows below still pay from there (a lower bound of a path entering
    that quarter: it lies in that block), so the values stay lower bounds, only less tight within ``n``
    quarters of the edge.  When the edge falls in the chunk's overlap (where the coarse bound is not exact)
    the segment runs to ``end``, past which no path goes (the chunks' own rule).  ``f_lo``, ``f_hi``:
    :func:`document_quarters`; ``fine``, ``low``: float32 (n + 1, >= 2 (end - J0) + 1), (n, >= 2 (end - J0) + SPAN).
    """
    n = coarse.shape[0] - 1
    width = J1 - J0
    last = col
    b = col + 1
    while b < width and b - last <= FINE_MERGE:
        if coarse[0, b] <= raw:
            last = b
        b += 1
    h0 = 2 * col
    h1 = 2 * (last + 1) + FINE_MARGIN
    edge = h1 // 2 < width
    if not edge:
        h1 = 2 * (end - J0)
    quarters = h1 - h0
    for g in range(p_lo.shape[0]):  # quarter 2 J0 + h of the document is the chunk's quarter h
        box_distances(f_lo, f_hi, 2 * J0 + h0, quarters, p_lo, p_hi, g, scale, low[g])
    fine[n, h0:h1 + 1] = 0.0
    for i in range(n):
        fine[i, h1] = coarse[i, h1 // 2] if edge else np.inf
    _recurrence(fine, low, n, h0, quarters)
    return h1 // 2 if edge else width


@njit(nogil=True, cache=True, inline="always")
def fine_pays(coarse_startable, fine_startable):
    """Whether the fine bound is worth building for the next chunks of a document: it left startable clearly
    fewer blocks than the coarse one (a loose threshold, such as the normalised cost's ``tau`` times the longest
    ``n + L``, leaves them all startable under both, and the fine bound then only costs)."""
    return fine_startable * FINE_KEEPS < coarse_startable * (FINE_KEEPS - 1)


@njit(nogil=True, cache=True, inline="always")
def start_bound(use_fine, coarse, fine, col):
    """The least cost of a whole match starting in block ``col`` of the chunk."""
    if use_fine:
        return min(fine[0, 2 * col], fine[0, 2 * col + 1])
    return coarse[0, col]


@njit(nogil=True, cache=True, inline="always")
def row_bounds(use_fine, coarse, fine, col, r0, r1, after):
    """``after[i]`` for rows ``[r0, r1)``: the least the rows below ``i`` add to a path through block ``col``.

    A cell of the block is followed by an entry to row ``i + 1`` 0-3 frames right: in the block or the next
    (coarse), in the block's two quarters or the next block's first (fine).
    """
    if use_fine:
        h = 2 * col
        for i in range(r0, r1):
            after[i] = min(fine[i + 1, h], min(fine[i + 1, h + 1], fine[i + 1, h + 2]))
    else:
        for i in range(r0, r1):
            after[i] = min(coarse[i + 1, col], coarse[i + 1, col + 1])
