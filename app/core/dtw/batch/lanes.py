"""One query against several documents at once, one document per SIMD lane.

A single DTW is bound by its dependent ``min``/``add`` chain along a row.
Running :data:`LANES` documents side by side gives LLVM independent chains to
put in one vector register, which is what makes one-query-many-documents and
the all-pairs matrix fast.  Documents are packed into *batches* of
:data:`LANES` documents of similar length (sorted by length so the padding is
small), each batch laid out ``(frames, d, LANES)`` and flattened, so the
lanes of one frame and dimension are one contiguous vector and the ``d``
vectors of a frame are adjacent (one pointer and constant offsets: with
``(d, frames, LANES)`` LLVM kept one pointer per dimension and ran out of
registers).  Padding frames are zeros: a cell only depends on cells to its
left and above, so columns past a document's end never influence its result.  The vector code itself is in
:mod:`app.core.dtw.codegen.simd`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from app.core.dtw.codegen.simd import LANES, row_pair_scan, row_scan
from app.core.dtw.codegen.target import vector_bytes
from app.core.dtw.pair.kernels import band_offsets
from app.core.dtw.pair.wave import wave_lanes_cost


@dataclass(frozen=True)
class PackedDocuments:
    """Documents packed into lane batches.

    Attributes
    ----------
    flat : ndarray, (sum over batches of d * frames * LANES,)
        Batch ``k`` is ``flat[offsets[k]:offsets[k+1]]``, a flattened
        ``(frames_k, d, LANES)`` block.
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
        block = flat[offsets[k] : offsets[k + 1]].reshape(-1, d, LANES)
        for lane, idx in enumerate(members[k]):
            if idx >= 0:
                block[: len(documents[idx]), :, lane] = documents[idx]
    return PackedDocuments(flat, offsets, members, lengths)


def lane_band_offsets(n: int, lengths: np.ndarray, band: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-lane band offsets ``(a, b)`` (int64, (..., LANES)) for a query of ``n`` frames."""
    a = np.empty(lengths.shape, dtype=np.int64)
    b = np.empty(lengths.shape, dtype=np.int64)
    for idx, m in np.ndenumerate(lengths):
        a[idx], b[idx] = band_offsets(n, int(m), band)
    return a, b


#: Frames per column chunk: the chunk of the batch (d * CHUNK * LANES values, 40 KB for d = 10 in
#: float64) stays in L1 while every query row passes over it.  48, 64 and 80 measured within a few
#: per cent of each other at 500 x 1,270 frames; 64 was up to 10 % faster than 48 at 60 x 60 (one
#: chunk per row instead of two), 32 mostly 7-13 % slower (per-call overhead).
CHUNK = 64

#: Query rows and batch frames from which :func:`lanes_cost` may run each lane through the wavefront
#: kernel instead (below, its blocks of 8 rows and 7 ramp steps per block cost more than they save).
WAVE_MIN_ROWS = WAVE_MIN_FRAMES = 256

#: ... and only when the batch's padding (``LANES * frames`` over the lanes' summed lengths: cells this
#: kernel computes for nothing) is at least this, by vector width in bytes.  The wavefront computes no
#: padding but does more per cell.  Measured (docs/performance.md; Ice Lake, d = 10, ns per useful
#: cell, one core, batches of sorted lengths): AVX-512 wavefront 1.24-1.67 against 1.29-1.44 here at
#: 500 x 1202-1272 frames (padding 1.03) and slower here with the matrix's padding (0.89x the
#: wavefront path on a 24 x 24 matrix); AVX2 wavefront 1.76-1.98 against 1.46-1.68 here, SSE2
#: 3.3-3.9 against 3.0-3.2: the crossover is at ~1.2x padding.
WAVE_PADDING_BY_WIDTH = {64: 1.0, 32: 1.2, 16: 1.2}
WAVE_MIN_PADDING = WAVE_PADDING_BY_WIDTH.get(vector_bytes(), 1.2)

_INF_ROW = np.iinfo(np.int64).max


@njit(nogil=True, cache=True)
def row_windows(n, a, b, frames):
    """Per-row, per-lane windows and their union and intersection.

    Returns ``lo``, ``hi`` (n, LANES): lane ``l`` of row ``i`` visits columns
    ``[lo, hi]``, its band cut at the batch's ``frames``.  Not at its own
    document's end: the columns past it (zero padding) get finite values that
    no cell of the document depends on (a cell depends only on cells left of
    and above it), so they need no mask, and a batch without a band runs
    unmasked over whole rows.  ``ulo``, ``uhi`` (n,):
    the union of the lanes' windows; ``flo``, ``fhi`` (n,): their intersection
    (empty when ``flo > fhi``).  All int64, nondecreasing in ``i``.
    """
    lo = np.empty((n, LANES), dtype=np.int64)
    hi = np.empty((n, LANES), dtype=np.int64)
    ulo = np.empty(n, dtype=np.int64)
    uhi = np.empty(n, dtype=np.int64)
    flo = np.empty(n, dtype=np.int64)
    fhi = np.empty(n, dtype=np.int64)
    for i in range(n):
        ulo[i], uhi[i], flo[i], fhi[i] = _INF_ROW, -1, -1, _INF_ROW
        for lane in range(LANES):
            lo[i, lane] = max(0, i - a[lane])
            hi[i, lane] = min(frames - 1, i + b[lane])
            ulo[i] = min(ulo[i], lo[i, lane])
            uhi[i] = max(uhi[i], hi[i, lane])
            flo[i] = max(flo[i], lo[i, lane])
            fhi[i] = min(fhi[i], hi[i, lane])
    return lo, hi, ulo, uhi, flo, fhi


@njit(nogil=True, cache=True)
def _fill(row, start, stop, value):
    """``row[start:stop] = value`` on int64 bounds (an empty range does nothing)."""
    for t in range(start, stop):
        row[t] = value


@njit(nogil=True, cache=True)
def lanes_cost(q, flat, lengths, a, b, out):
    """Accumulated DTW cost of ``q`` (n, d) against every lane of one packed batch.

    ``flat`` is the batch's flattened ``(frames, d, LANES)`` block; ``lengths``,
    ``a``, ``b`` (LANES,) give each lane's document length and band offsets.
    The costs are written to ``out`` (LANES,).  The columns are taken in
    chunks of :data:`CHUNK` frames, and the query rows whose windows meet the
    chunk are run over it two at a time by :func:`~app.core.dtw.codegen.simd.row_pair_scan`
    (costs and scan in one loop; :func:`~app.core.dtw.codegen.simd.row_scan` for an odd
    last row), so the chunk's frames come from L1 for every row.
    Between chunks, ``edge[i]`` keeps row ``i``'s last column (the next
    chunk's left neighbours).  Long queries against long documents go to
    :func:`app.core.dtw.pair.wave.wave_lanes_cost` when the batch's padding makes
    that faster (:data:`WAVE_MIN_ROWS`, :data:`WAVE_MIN_FRAMES`, :data:`WAVE_MIN_PADDING`).
    """
    n, d = q.shape
    frames = flat.shape[0] // (d * LANES)
    if n >= WAVE_MIN_ROWS and frames >= WAVE_MIN_FRAMES and frames * LANES >= WAVE_MIN_PADDING * lengths.sum():
        wave_lanes_cost(q, flat, lengths, a, b, out)  # the same values, bit for bit
        return
    inf = np.inf
    lo, hi, ulo, uhi, flo, fhi = row_windows(n, a, b, frames)
    edge = np.full(n * LANES, inf, dtype=q.dtype)  # D(i, c0 - 1) per row and lane
    size = (CHUNK + 1) * LANES
    prev = np.empty(size, dtype=q.dtype)
    cur = np.empty(size, dtype=q.dtype)
    left = np.empty(2 * LANES, dtype=q.dtype)  # each row's value left of its first column, then its last
    first = 0  # the rows whose windows meet the chunk: [first, last)
    last = 0
    for c0 in range(0, frames, CHUNK):
        c1 = min(c0 + CHUNK, frames)
        end = (c1 - c0 + 1) * LANES
        while first < n and uhi[first] < c0:
            first += 1
        while last < n and ulo[last] < c1:
            last += 1
        # the row above the first one: inf but for its column c0 - 1 (the virtual D(-1, -1) = 0 above row 0)
        _fill(prev, 0, end, inf)
        if first == 0:
            if c0 == 0:
                _fill(prev, 0, LANES, 0.0)
        elif uhi[first - 1] == c0 - 1:
            for lane in range(LANES):
                prev[lane] = edge[(first - 1) * LANES + lane]
        i = first
        while i < last:
            pair = i + 1 < last
            r = i + 1 if pair else i  # the row this call ends with
            s0 = max(c0, ulo[i])
            s1 = min(c1, uhi[r] + 1)
            f0 = min(max(max(flo[i], flo[r]), s0), s1)
            f1 = min(max(min(fhi[i], fhi[r]) + 1, f0), s1)
            for lane in range(LANES):
                left[lane] = edge[i * LANES + lane]  # D(i, c0 - 1); inf when s0 > c0 (never computed)
                left[LANES + lane] = edge[r * LANES + lane]
                cur[lane] = edge[r * LANES + lane]  # the next call's diagonal at column c0
            _fill(cur, LANES, (s0 - c0 + 1) * LANES, inf)
            _fill(cur, (s1 - c0 + 1) * LANES, end, inf)
            args = (prev, cur, left, np.uint64(c0), np.uint64(s0), np.uint64(f0), np.uint64(f1), np.uint64(s1))
            if pair:
                row_pair_scan(flat, q[i], lo[i], hi[i], q[r], lo[r], hi[r], *args)
            else:
                row_scan(flat, q[i], lo[i], hi[i], *args)
            done = s1 == c1  # else the rows end inside the chunk: inf at its last column
            for lane in range(LANES):
                edge[i * LANES + lane] = left[lane] if done else inf
                edge[r * LANES + lane] = left[(LANES if pair else 0) + lane] if done else inf
            prev, cur = cur, prev
            i = r + 1
        if last == n:  # prev is the last row
            for lane in range(LANES):
                j = lengths[lane] - 1
                if c0 <= j < c1:
                    out[lane] = prev[(j - c0 + 1) * LANES + lane]
