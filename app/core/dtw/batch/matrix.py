"""All-pairs DTW distances on every core: numba ``prange`` over (query, batch) tasks."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from app.core.dtw.batch.lanes import LANES, lane_band_offsets, lanes_cost, pack_documents
from app.core.dtw.pair import kernels as _k
from app.core.dtw.pair.inputs import as_sequences, check_band, check_normalization, common_dtype


@njit(nogil=True, cache=True, parallel=True)
def _matrix_lanes(q_flat, q_offsets, d_flat, d_offsets, lengths, a, b, task_query, task_batch, out):
    """``out[qi, batch, lane]`` = cost of query ``qi`` against each packed document.

    Task ``t`` is ``(task_query[t], task_batch[t])``, query-major.  (Largest-first
    ordering with dynamic scheduling measured slower on the 100 x 100 matrix.)
    """
    for task in prange(task_query.shape[0]):
        qi = task_query[task]
        k = task_batch[task]
        q = q_flat[q_offsets[qi] : q_offsets[qi + 1]]
        lanes_cost(q, d_flat[d_offsets[k] : d_offsets[k + 1]], lengths[k], a[qi, k], b[qi, k], out[qi, k])


@njit(nogil=True, cache=True, parallel=True)
def _matrix_path_length(q_flat, q_offsets, d_flat, d_offsets, d_lengths, band, out):
    """``out[qi, di]`` = cost / optimal path length, one pair per task."""
    n_queries = q_offsets.shape[0] - 1
    n_docs = d_lengths.shape[0]
    dims = q_flat.shape[1]
    for task in prange(n_queries * n_docs):
        qi = task // n_docs
        di = task % n_docs
        q = q_flat[q_offsets[qi] : q_offsets[qi + 1]]
        ct = d_flat[d_offsets[di] : d_offsets[di + 1]].reshape((dims, d_lengths[di]))
        n = q.shape[0]
        m = d_lengths[di]
        if band < 0:
            a = b = _k.NO_BAND
        else:
            a = band + max(0, n - m)
            b = band + max(0, m - n)
        cost, length = _k.pair_cost_path_length(q, ct, a, b, np.inf)
        out[qi, di] = cost / length


def distance_matrix(queries, documents, band: int | None = None, normalization: str = "none") -> np.ndarray:
    """DTW distance of every query to every document, computed on all cores.

    Parameters
    ----------
    queries, documents : sequence of array_like, each (T, d)
        Feature sequences of any lengths and one common d.
    band, normalization
        As in :func:`app.core.dtw.dtw_distance`.

    Returns
    -------
    ndarray, (n_queries, n_documents)
        float32 when every input is float32, else float64.  The thread count is
        numba's (``numba.set_num_threads``).
    """
    check_normalization(normalization)
    band = check_band(band)
    dtype = common_dtype(*queries, *documents)
    qs = as_sequences(queries, dtype, "queries")
    docs = as_sequences(documents, dtype, "documents", qs[0].shape[1])
    q_flat = np.ascontiguousarray(np.concatenate(qs))
    q_offsets = np.cumsum([0] + [len(q) for q in qs]).astype(np.int64)
    if normalization == "path_length":
        d_flat = np.concatenate([np.ascontiguousarray(doc.T).ravel() for doc in docs])
        d_lengths = np.array([len(doc) for doc in docs], dtype=np.int64)
        d_offsets = np.cumsum(np.concatenate([[0], d_lengths * qs[0].shape[1]])).astype(np.int64)
        out = np.empty((len(qs), len(docs)), dtype=dtype)
        _matrix_path_length(q_flat, q_offsets, d_flat, d_offsets, d_lengths, -1 if band is None else band, out)
        return out
    packed = pack_documents(docs, dtype)
    n_batches = len(packed.members)
    a = np.empty((len(qs), n_batches, LANES), dtype=np.int64)
    b = np.empty_like(a)
    for qi, q in enumerate(qs):
        a[qi], b[qi] = lane_band_offsets(len(q), packed.lengths, band)
    lanes_out = np.empty((len(qs), n_batches, LANES), dtype=dtype)
    task_query = np.repeat(np.arange(len(qs), dtype=np.int64), n_batches)
    task_batch = np.tile(np.arange(n_batches, dtype=np.int64), len(qs))
    _matrix_lanes(q_flat, q_offsets, packed.flat, packed.offsets, packed.lengths, a, b,
                  task_query, task_batch, lanes_out)
    out = np.empty((len(qs), len(docs)), dtype=dtype)
    used = packed.members >= 0
    out[:, packed.members[used]] = lanes_out[:, used]
    if normalization == "n_plus_m":
        n = np.array([len(q) for q in qs])[:, None]
        m = np.array([len(doc) for doc in docs])[None, :]
        out /= (n + m).astype(dtype)
    return out


def distances_to(query, documents, band: int | None = None, normalization: str = "none") -> np.ndarray:
    """DTW distance of one query to each document (n_documents,), on all cores."""
    return distance_matrix([query], documents, band, normalization)[0]
