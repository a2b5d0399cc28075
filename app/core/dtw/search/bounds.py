"""Lower bounds of the DTW cost for exact search (UCR-suite style), multivariate.

Every warping path visits every row ``i`` at least once, inside the band
``[i - a, i + b]``, and every column ``j`` at least once.  The cost of the
cell it visits is at least the Euclidean distance from the frame to the
axis-aligned box (per-dimension min/max) around the other sequence's frames in
the band, so summing these box distances over rows (or over columns) bounds the
accumulated cost from below (LB_Keogh, with the envelope of the document or of
the query).  Without a band the box is the whole other sequence: still valid,
just loose.  A path has at least ``max(n, m)`` cells, so when it is longer
than the side summed over, each extra cell adds at least the smallest term
(:func:`column_bound`, :func:`document_row_bounds`).  LB_Kim here is the first
plus last cell, which every path visits.

The search (:mod:`app.core.dtw.search.topk`) uses :func:`range_tables` +
:func:`column_bound` (query envelope, sparse tables built once per query) and
:func:`document_row_bounds` (document envelope, whose per-row terms also give
the early-abandoning tail); :func:`sliding_envelope` and the ``lb_keogh_*``
functions are the plain forms, kept as references for the tests.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from app.core.dtw.pair.kernels import NO_BAND

#: Bounds need not be bit-exact (the search compares them with a slack), so they keep every fast flag but the
#: ``inf``/``NaN`` ones.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(nogil=True, cache=True)
def sliding_envelope(x, n_out, a, b):
    """Per-dimension min/max of ``x`` (m, d) over windows ``[i - a, i + b]``, ``i < n_out``.

    Returns ``lower, upper`` of shape (n_out, d); a monotone deque per
    dimension makes it O((n_out + m) d) whatever the window width.
    """
    m, d = x.shape
    lower = np.empty((n_out, d), dtype=x.dtype)
    upper = np.empty((n_out, d), dtype=x.dtype)
    if a >= n_out - 1 and b >= m - 1:  # every window is the whole sequence (no band)
        for k in range(d):
            lo = hi = x[0, k]
            for t in range(1, m):
                lo = min(lo, x[t, k])
                hi = max(hi, x[t, k])
            lower[:, k] = lo
            upper[:, k] = hi
        return lower, upper
    min_q = np.empty(m, dtype=np.int64)
    max_q = np.empty(m, dtype=np.int64)
    for k in range(d):
        min_head = min_tail = max_head = max_tail = 0
        pushed = 0
        for i in range(n_out):
            last = min(m - 1, i + b)
            while pushed <= last:
                v = x[pushed, k]
                while min_tail > min_head and x[min_q[min_tail - 1], k] >= v:
                    min_tail -= 1
                min_q[min_tail] = pushed
                min_tail += 1
                while max_tail > max_head and x[max_q[max_tail - 1], k] <= v:
                    max_tail -= 1
                max_q[max_tail] = pushed
                max_tail += 1
                pushed += 1
            first = max(0, i - a)
            while min_q[min_head] < first:
                min_head += 1
            while max_q[max_head] < first:
                max_head += 1
            lower[i, k] = x[min_q[min_head], k]
            upper[i, k] = x[max_q[max_head], k]
    return lower, upper


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def box_distance_sum(x, lower, upper, abandon):
    """Sum over frames of the Euclidean distance from ``x[i]`` to the box ``[lower[i], upper[i]]``.

    Stops early (returning the partial sum, still a valid bound) once it exceeds ``abandon``.
    """
    n, d = x.shape
    total = 0.0
    for i in range(n):
        sq = 0.0
        for k in range(d):
            v = x[i, k]
            if v > upper[i, k]:
                e = v - upper[i, k]
                sq += e * e
            elif v < lower[i, k]:
                e = lower[i, k] - v
                sq += e * e
        total += np.sqrt(sq)
        if total > abandon:
            return total
    return total


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def lb_kim(q, c):
    """Cost of the first and the last cell, both on every warping path."""
    n = q.shape[0]
    m = c.shape[0]
    first = np.sqrt(np.sum((q[0] - c[0]) ** 2))
    if n == 1 and m == 1:
        return first
    return first + np.sqrt(np.sum((q[n - 1] - c[m - 1]) ** 2))


@njit(nogil=True, cache=True)
def lb_keogh_query_envelope(q, c, a, b, abandon):
    """LB_Keogh of the document frames against the query's envelope (a column bound)."""
    # column j pairs with rows [j - b, j + a]: the transposed band
    lower, upper = sliding_envelope(q, c.shape[0], b, a)
    return box_distance_sum(c, lower, upper, abandon)


@njit(nogil=True, cache=True)
def lb_keogh_document_envelope(q, c, a, b, abandon):
    """LB_Keogh of the query frames against the document's envelope (a row bound)."""
    lower, upper = sliding_envelope(c, q.shape[0], a, b)
    return box_distance_sum(q, lower, upper, abandon)


@njit(nogil=True, cache=True)
def range_tables(x):
    """Sparse tables of ``x`` (n, d) for O(1) window min/max: ``tmin[l, i] = x[i : i + 2**l].min(0)``.

    Returns ``tmin, tmax`` (levels, n, d) and ``log2`` (n + 1,) int64, the
    floor of log2 of each window width.  Built once per query, they give the
    query envelope over any band window in two lookups, so it is not rebuilt
    for every document length.
    """
    n, d = x.shape
    log2 = np.zeros(n + 1, dtype=np.int64)
    for w in range(2, n + 1):
        log2[w] = log2[w // 2] + 1
    levels = log2[n] + 1
    tmin = np.empty((levels, n, d), dtype=x.dtype)
    tmax = np.empty((levels, n, d), dtype=x.dtype)
    tmin[0] = x
    tmax[0] = x
    for lev in range(1, levels):
        half = 1 << (lev - 1)
        for i in range(n - (1 << lev) + 1):
            for k in range(d):
                tmin[lev, i, k] = min(tmin[lev - 1, i, k], tmin[lev - 1, i + half, k])
                tmax[lev, i, k] = max(tmax[lev - 1, i, k], tmax[lev - 1, i + half, k])
    return tmin, tmax, log2


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def column_bound(c, tmin, tmax, log2, a, b):
    """LB_Keogh of the document ``c`` (m, d) against the query envelope, plus the extra cells.

    Column ``j`` is crossed by rows ``[j - b, j + a]`` of the query (the band
    transposed); its frame's distance ``s[j]`` to the query's box over those
    rows is a lower bound of every cell of the column.  A path has at least
    ``max(n, m)`` cells and crosses every column, so the cost is at least
    ``sum(s) + max(0, n - m) * min(s)``.  ``tmin``, ``tmax``, ``log2`` from
    :func:`range_tables` of the query.
    """
    m, d = c.shape
    n = tmin.shape[1]
    zero = c.dtype.type(0)
    total = 0.0
    smallest = np.inf
    for j in range(m):
        lo = max(0, j - b)
        hi = min(n - 1, j + a)
        lev = log2[hi - lo + 1]
        lo2 = hi - (1 << lev) + 1
        sq = zero
        for k in range(d):
            v = c[j, k]
            upper = max(tmax[lev, lo, k], tmax[lev, lo2, k])
            lower = min(tmin[lev, lo, k], tmin[lev, lo2, k])
            e = max(max(v - upper, lower - v), zero)
            sq += e * e
        s = np.sqrt(sq)
        total += s
        smallest = min(smallest, s)
    return total + max(0, n - m) * smallest


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def row_distances(q, lower, upper, out):
    """``out[i]`` = distance of query frame ``q[i]`` to the box ``[lower, upper]`` (d,) of a document.

    Without a band the document's envelope is its whole min/max box for every
    row.  Returns ``min(out)``.
    """
    n, d = q.shape
    zero = q.dtype.type(0)
    smallest = np.inf
    for i in range(n):
        sq = zero
        for k in range(d):
            v = q[i, k]
            e = max(max(v - upper[k], lower[k] - v), zero)
            sq += e * e
        out[i] = np.sqrt(sq)
        smallest = min(smallest, out[i])
    return smallest


@njit(nogil=True, cache=True, fastmath=FASTMATH)
def band_row_distances(q, c, a, b, scratch, out):
    """:func:`row_distances` against the document's envelope over the band, without building it.

    Row ``i`` meets columns ``[i - a, i + b]`` of ``c`` (m, d).  The window
    min/max come from block prefix and suffix extrema (van Herk / Gil-Werman,
    blocks of the window width): about three comparisons per frame and
    dimension, vectorised across dimensions.  ``scratch`` is a (4, >= m, d)
    buffer of ``c``'s dtype.  Returns ``min(out)``.
    """
    n, d = q.shape
    m = c.shape[0]
    w = min(a + b + 1, m)
    pre_lo, pre_hi, suf_lo, suf_hi = scratch[0], scratch[1], scratch[2], scratch[3]
    for t in range(m):
        start = t % w == 0
        for k in range(d):
            v = c[t, k]
            pre_lo[t, k] = v if start else min(pre_lo[t - 1, k], v)
            pre_hi[t, k] = v if start else max(pre_hi[t - 1, k], v)
    for t in range(m - 1, -1, -1):
        end = t == m - 1 or (t + 1) % w == 0
        for k in range(d):
            v = c[t, k]
            suf_lo[t, k] = v if end else min(suf_lo[t + 1, k], v)
            suf_hi[t, k] = v if end else max(suf_hi[t + 1, k], v)
    zero = q.dtype.type(0)
    smallest = np.inf
    for i in range(n):
        lo = max(0, i - a)
        hi = min(m - 1, i + b)
        same = lo // w == hi // w
        sq = zero
        for k in range(d):
            if not same:
                lower = min(suf_lo[lo, k], pre_lo[hi, k])
                upper = max(suf_hi[lo, k], pre_hi[hi, k])
            elif lo % w == 0:  # the window starts its block: prefix extrema up to hi
                lower, upper = pre_lo[hi, k], pre_hi[hi, k]
            else:  # it ends its block (or the document): suffix extrema from lo
                lower, upper = suf_lo[lo, k], suf_hi[lo, k]
            v = q[i, k]
            e = max(max(v - upper, lower - v), zero)
            sq += e * e
        out[i] = np.sqrt(sq)
        smallest = min(smallest, out[i])
    return smallest


@njit(nogil=True, cache=True)
def document_row_bounds(q, c, boxes_doc, a, b, band, scratch, rows, tail):
    """LB_Keogh of the query against the document envelope, with its per-row terms.

    ``rows`` (n,) receives the terms (:func:`row_distances` with the box
    ``boxes_doc`` (2, d) when ``band < 0``, else :func:`band_row_distances`),
    ``tail`` (n + 1,) their suffix sums (``tail[n]`` is left 0).  Returns the
    bound: ``tail[0]`` plus the extra cells of a path longer than n.
    """
    n = q.shape[0]
    if band < 0:
        smallest = row_distances(q, boxes_doc[0], boxes_doc[1], rows)
    else:
        smallest = band_row_distances(q, c, a, b, scratch, rows)
    for i in range(n - 1, -1, -1):
        tail[i] = tail[i + 1] + rows[i]
    return tail[0] + max(0, c.shape[0] - n) * smallest
