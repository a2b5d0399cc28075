"""Drivers of the wavefront kernel (:mod:`app.core.dtw.pair.wavefront`): one pair, or each lane of a packed batch.

The document is copied once into a padded ``(d, stride)`` layout (eight zero
frames in front, at least eight behind, so the kernel's unaligned loads of
frames ``t - 7 .. t`` never leave the array); the query is taken eight rows
at a time.  Row buffers hold column ``j`` at ``OFFSET + j``; the slot of
column ``-1`` holds the virtual ``D(-1, -1) = 0`` for the first block.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.codegen.cache import drop_stale_caches
from app.core.dtw.pair.wavefront import OFFSET, WAVE, wave_block

drop_stale_caches()  # before any kernel below is loaded from the cache

#: A step index no lane reaches: the window of an unused lane.
_NEVER = 1 << 62


@njit(nogil=True, cache=True)
def padded_stride(m):
    """Row length of the padded document for ``m`` frames.

    A multiple of 8 with ``stride / 8`` odd, so the ``d`` streams of one step
    fall into different L1 sets (a power-of-two stride puts them all in one).
    """
    stride = (m + 16 + 7) // 8 * 8
    if (stride // 8) % 2 == 0:
        stride += 8
    return stride


@njit(nogil=True, cache=True)
def pad_document(ct, doc, stride):
    """``doc[k * stride + 8 + j] = ct[k, j]`` for ``ct`` (d, m), zeros elsewhere."""
    d, m = ct.shape
    doc[: d * stride] = 0.0
    for k in range(d):
        row = doc[k * stride + 8: k * stride + 8 + m]
        row[:] = ct[k]


@njit(nogil=True, cache=True)
def pad_lane(flat, frames, lane, m, d, doc, stride):
    """Lane ``lane`` (``m`` frames) of a packed ``(frames, d, LANES)`` batch, padded like :func:`pad_document`."""
    lanes = flat.shape[0] // (d * frames)
    doc[: d * stride] = 0.0
    for j in range(m):
        for k in range(d):
            doc[k * stride + 8 + j] = flat[(j * d + k) * lanes + lane]


@njit(nogil=True, cache=True)
def wave_cost(q, doc, stride, m, a, b, abandon):
    """Accumulated DTW cost of ``q`` (n, d) against a padded document of ``m`` frames.

    ``a``, ``b``: band offsets (row ``i`` visits columns ``[i - a, i + b]``).
    Returns ``inf`` as soon as a whole row exceeds ``abandon`` (checked after
    every block of eight rows; costs only grow along a path, so the result is
    the same as a row-by-row test).
    """
    n, d = q.shape
    inf = np.inf
    prev = np.full(OFFSET + m + 16, inf, dtype=q.dtype)
    nxt = np.full(OFFSET + m + 16, inf, dtype=q.dtype)
    prev[OFFSET - 1] = 0.0  # virtual D(-1, -1) = 0 starts the path at (0, 0)
    qblock = np.zeros(d * WAVE, dtype=q.dtype)
    first = np.empty(WAVE, dtype=np.int64)
    last = np.empty(WAVE, dtype=np.int64)
    row_min = np.empty(WAVE, dtype=q.dtype)
    for i0 in range(0, n, WAVE):
        top = min(WAVE, n - i0) - 1  # lane of row i0; lanes above it are unused
        t0 = _NEVER
        t1 = 0
        for s in range(WAVE):
            if s <= top:
                row = i0 + top - s
                first[s] = max(0, row - a) + WAVE - 1 - s  # lane s is at column t - 7 + s
                last[s] = min(m - 1, row + b) + WAVE - 1 - s
                t0 = min(t0, first[s])
                t1 = max(t1, last[s] + 1)
                for k in range(d):
                    qblock[k * WAVE + s] = q[row, k]
            else:
                first[s] = _NEVER
                last[s] = -1
                for k in range(d):
                    qblock[k * WAVE + s] = 0.0
        full0 = full1 = t1
        if top == WAVE - 1:  # steps where every lane is inside its band need no mask
            full0 = max(t0, first.max())
            full1 = max(full0, min(t1, last.min() + 1))
        wave_block(doc, np.uint64(stride), qblock, prev, nxt, np.uint64(t0), np.uint64(t1), np.uint64(full0),
                   np.uint64(full1), first, last, np.uint64(top), row_min)
        if i0 == 0:
            prev[OFFSET - 1] = inf
        # right of the last row's band: the next block reads it as "up"; it may hold a row from two blocks ago
        nxt[OFFSET + min(m - 1, i0 + top + b) + 1] = inf
        for s in range(top + 1):
            if row_min[s] > abandon:
                return inf
        prev, nxt = nxt, prev
    return prev[OFFSET + m - 1]


@njit(nogil=True, cache=True)
def wave_pair_cost(q, ct, a, b, abandon):
    """:func:`wave_cost` of ``q`` (n, d) against ``ct`` (d, m, the document transposed)."""
    m = ct.shape[1]
    stride = padded_stride(m)
    doc = np.empty(ct.shape[0] * stride, dtype=ct.dtype)
    pad_document(ct, doc, stride)
    return wave_cost(q, doc, stride, m, a, b, abandon)


@njit(nogil=True, cache=True)
def wave_lanes_cost(q, flat, lengths, a, b, out):
    """Each lane of a packed batch (see :func:`app.core.dtw.batch.lanes.lanes_cost`) by :func:`wave_cost`."""
    d = q.shape[1]
    lanes = lengths.shape[0]
    frames = flat.shape[0] // (d * lanes)
    stride = padded_stride(frames)
    doc = np.empty(d * stride, dtype=q.dtype)
    for lane in range(lanes):
        m = lengths[lane]
        pad_lane(flat, frames, lane, m, d, doc, stride)
        out[lane] = wave_cost(q, doc, stride, m, a[lane], b[lane], np.inf)
