"""One query against several documents at once, one document per SIMD lane.

A single DTW is bound by its dependent ``min``/``add`` chain along a row.
Running :data:`LANES` documents side by side gives LLVM independent chains to
put in one vector register, which is what makes one-query-many-documents and
the all-pairs matrix fast.  Documents are packed into *batches* of
:data:`LANES` documents of similar length (sorted by length so the padding is
small), each batch laid out ``(d, frames, LANES)`` and flattened, so the
lanes of one frame are one contiguous vector.  Padding frames are zeros: a
cell only depends on cells to its left and above, so columns past a
document's end never influence its result.  The vector code itself is in
:mod:`app.core.dtw.simd`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from app.core.dtw.kernels import FASTMATH, band_offsets
from app.core.dtw.simd import LANES, chunk_costs, scan_lanes
from app.core.dtw.wave import wave_lanes_cost


@dataclass(frozen=True)
class PackedDocuments:
    """Documents packed into lane batches.

    Attributes
    ----------
    flat : ndarray, (sum over batches of d * frames * LANES,)
        Batch ``k`` is ``flat[offsets[k]:offsets[k+1]]``, a flattened
        ``(d, frames_k, LANES)`` block.
    offsets : ndarray of int64, (n_batches + 1,)
    members : ndarray of int64, (n_batches, LANES)
        Original document index in each lane, ``-1`` for an empty lane.
    lengths : ndarray of int64, (n_batches, LANES)
        Frames of each lane's document (1 for empty lanes).
    """

    flat: np.ndarray
    offsets: np.ndarray
    members: np.ndarray
    lengths: np.ndarray


def pack_documents(documents: list[np.ndarray], dtype) -> PackedDocuments:
    """Sort ``documents`` (each (m, d)) by length and pack them into lane batches."""
    d = documents[0].shape[1]
    order = np.argsort([len(doc) for doc in documents], kind="stable")
    n_batches = -(-len(documents) // LANES)
    members = np.full((n_batches, LANES), -1, dtype=np.int64)
    members.flat[: len(order)] = order
    lengths = np.ones((n_batches, LANES), dtype=np.int64)
    offsets = np.zeros(n_batches + 1, dtype=np.int64)
    for k in range(n_batches):
        for lane, idx in enumerate(members[k]):
            if idx >= 0:
                lengths[k, lane] = len(documents[idx])
        offsets[k + 1] = offsets[k] + d * lengths[k].max() * LANES
    flat = np.zeros(offsets[-1], dtype=dtype)
    for k in range(n_batches):
        block = flat[offsets[k] : offsets[k + 1]].reshape(d, -1, LANES)
        for lane, idx in enumerate(members[k]):
            if idx >= 0:
                block[:, : len(documents[idx]), lane] = documents[idx].T
    return PackedDocuments(flat, offsets, members, lengths)


def lane_band_offsets(n: int, lengths: np.ndarray, band: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-lane band offsets ``(a, b)`` (int64, (..., LANES)) for a query of ``n`` frames."""
    a = np.empty(lengths.shape, dtype=np.int64)
    b = np.empty(lengths.shape, dtype=np.int64)
    for idx, m in np.ndenumerate(lengths):
        a[idx], b[idx] = band_offsets(n, int(m), band)
    return a, b


# uint64 indices: signed ones make numba emit wrap-around selects (see dtw_kernels).
_ZERO = np.uint64(0)
_ONE = np.uint64(1)
_ULANES = np.uint64(LANES)


#: Frames per column chunk: the chunk's costs for two rows stay in L1.
CHUNK = 64
_UCHUNK = np.uint64(CHUNK)

#: From this many query rows and batch frames on, :func:`lanes_cost` runs each
#: lane through the wavefront kernel instead (measured faster: ~1.15 vs ~0.8
#: Gcells/s at 500 x 1000, slower below ~250 x 250 where its per-block overhead
#: of 7 steps and the padding to 8 rows weigh more than the lanes' padding).
WAVE_MIN_ROWS = 256
WAVE_MIN_FRAMES = 256


@njit(nogil=True, cache=True)
def _row_windows(i, a, b, lengths, lo, hi, frames):
    """Per-lane windows ``lo``/``hi`` of row ``i`` (uint64, written in place) and their union."""
    j_lo = frames
    j_hi = _ZERO
    for lane in range(LANES):
        a_l = np.uint64(a[lane])
        lo[lane] = i - a_l if i > a_l else _ZERO
        hi[lane] = min(np.uint64(lengths[lane]) - _ONE, i + np.uint64(b[lane]))
        j_lo = min(j_lo, lo[lane])
        j_hi = max(j_hi, hi[lane])
    return j_lo, j_hi


@njit(nogil=True, cache=True)
def _mask_outside(cost, c0, c1, lo, hi):
    """``inf`` for the cells of the chunk outside each lane's window (band or document end)."""
    for lane in range(LANES):
        ul = np.uint64(lane)
        for j in range(c0, min(c1, lo[lane])):
            cost[(j - c0) * _ULANES + ul] = np.inf
        for j in range(max(c0, hi[lane] + _ONE), c1):
            cost[(j - c0) * _ULANES + ul] = np.inf


@njit(nogil=True, cache=True)
def _scan_chunk(cost, prev, cur, c0, c1, j_lo, j_hi):
    """Scan one row over the chunk's part of its window ``[j_lo, j_hi]``."""
    s0 = max(c0, j_lo)
    s1 = min(c1, j_hi + _ONE)
    if s0 < s1:
        scan_lanes(cost[(s0 - c0) * _ULANES :], prev[s0 * _ULANES :], cur[s0 * _ULANES :],
                    _ZERO, (s1 - s0) * _ULANES)


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def lanes_cost(q, flat, lengths, a, b, out):
    """Accumulated DTW cost of ``q`` (n, d) against every lane of one packed batch.

    ``flat`` is the batch's flattened ``(d, frames, LANES)`` block; ``lengths``,
    ``a``, ``b`` (LANES,) give each lane's document length and band offsets.
    The costs are written to ``out`` (LANES,).  Buffers use the flat index
    ``t = j * LANES + lane``, shifted by one frame so ``t`` holds column ``j-1``.
    Two query rows are processed per pass over the document, in chunks of
    :data:`CHUNK` frames, so each document load serves two rows and the costs
    stay in L1; row ``i + 1`` of a chunk is scanned right after row ``i``.
    Long queries against long documents go to :func:`app.core.dtw.wave.wave_lanes_cost`
    (:data:`WAVE_MIN_ROWS`, :data:`WAVE_MIN_FRAMES`).
    """
    per_dim = flat.shape[0] // q.shape[1]
    if q.shape[0] >= WAVE_MIN_ROWS and per_dim // LANES >= WAVE_MIN_FRAMES:
        wave_lanes_cost(q, flat, lengths, a, b, out)  # the same values, bit for bit
        return
    n = np.uint64(q.shape[0])
    frames = np.uint64(per_dim // LANES)
    inf = np.inf
    size = (frames + _ONE) * _ULANES
    prev = np.full(size, inf, dtype=q.dtype)
    cur = np.full(size, inf, dtype=q.dtype)
    nxt = np.full(size, inf, dtype=q.dtype)
    cost_a = np.empty(CHUNK * LANES, dtype=q.dtype)
    cost_b = np.empty(CHUNK * LANES, dtype=q.dtype)
    lo_a = np.empty(LANES, dtype=np.uint64)
    hi_a = np.empty(LANES, dtype=np.uint64)
    lo_b = np.empty(LANES, dtype=np.uint64)
    hi_b = np.empty(LANES, dtype=np.uint64)
    for lane in range(LANES):
        prev[lane] = 0.0  # virtual D(-1, -1) = 0
    i = _ZERO
    while i < n:
        two_rows = i + _ONE < n
        ja_lo, ja_hi = _row_windows(i, a, b, lengths, lo_a, hi_a, frames)
        jb_lo, jb_hi = ja_lo, ja_hi
        if two_rows:
            jb_lo, jb_hi = _row_windows(i + _ONE, a, b, lengths, lo_b, hi_b, frames)
        for lane in range(LANES):  # left neighbours of each row's first cell
            cur[ja_lo * _ULANES + np.uint64(lane)] = inf
            nxt[jb_lo * _ULANES + np.uint64(lane)] = inf
        c0 = ja_lo
        while c0 <= jb_hi:
            c1 = min(c0 + _UCHUNK, jb_hi + _ONE)
            # a single last row is computed twice against itself: simpler than a second kernel
            chunk_costs(flat, np.uint64(per_dim), q[i], q[i + _ONE] if two_rows else q[i],
                                c0, c1, cost_a, cost_b)
            _mask_outside(cost_a, c0, c1, lo_a, hi_a)
            _scan_chunk(cost_a, prev, cur, c0, c1, ja_lo, ja_hi)
            if two_rows:
                _mask_outside(cost_b, c0, c1, lo_b, hi_b)
                _scan_chunk(cost_b, cur, nxt, c0, c1, jb_lo, jb_hi)
            c0 = c1
        if i == _ZERO:
            for lane in range(LANES):
                prev[lane] = inf
        if two_rows:
            prev, cur, nxt = nxt, prev, cur
            i += np.uint64(2)
        else:
            prev, cur = cur, prev
            i += _ONE
    for lane in range(LANES):
        out[lane] = prev[np.uint64(lengths[lane]) * _ULANES + np.uint64(lane)]
