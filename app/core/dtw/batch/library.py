"""A document library prepared once for many DTW queries.

Validating, copying and packing every document on every query cost more than
the DTW itself for short documents (HDM05 at 30 Hz: ~49 frames, a 49 x 49 DTW
is a few microseconds).  :class:`DtwLibrary` does that work once: one flat
``(total_frames, d)`` array with offsets (the layout of the library's feature
store, which :meth:`DtwLibrary.from_flat` takes without copying), the same
documents transposed for the pair kernels, each document's whole-sequence
min/max box (the envelope without a band), and on first use the lanes packing
of :mod:`app.core.dtw.batch.lanes`.  :func:`app.core.dtw.search.topk.top_k` and
:func:`distances_to` accept it in place of a list of arrays; a query is cast to
the library's dtype.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numba import njit

from app.core.dtw.batch import matrix as _matrix
from app.core.dtw.batch.lanes import LANES, PackedDocuments, pack_documents
from app.core.dtw.pair.inputs import as_sequence, as_sequences, check_band, check_normalization, common_dtype
from app.core.dtw.pair.kernels import NO_BAND


@njit(nogil=True, cache=True)
def _transpose_and_box(flat, offsets, transposed, boxes):
    """Document ``k`` as a flattened (d, m_k) block at ``transposed[d * offsets[k]:]``; its min/max box."""
    d = flat.shape[1]
    for doc in range(offsets.shape[0] - 1):
        start, stop = offsets[doc], offsets[doc + 1]
        m = stop - start
        base = d * start
        for k in range(d):
            lo = hi = flat[start, k]
            for t in range(m):
                v = flat[start + t, k]
                transposed[base + k * m + t] = v
                lo = min(lo, v)
                hi = max(hi, v)
            boxes[doc, 0, k] = lo
            boxes[doc, 1, k] = hi


class DtwLibrary:
    """Feature sequences validated and packed once, for repeated DTW queries.

    Parameters
    ----------
    documents : sequence of array_like, each (m_k, d)
        Non-empty, finite, one common d (1-D means d = 1).
    dtype : {float32, float64} or None
        None: float32 when every document is float32, else float64.

    The arrays are taken as they are at construction: changing a document
    afterwards leaves the transposed copy and the boxes stale.

    Attributes
    ----------
    flat : ndarray, (total_frames, d)
        The documents back to back, C-contiguous, read-only.
    offsets : ndarray of int64, (n_documents + 1,)
        Document ``k`` is ``flat[offsets[k]:offsets[k + 1]]``.
    lengths : ndarray of int64, (n_documents,)
    transposed : ndarray, (total_frames * d,)
        Document ``k`` as a (d, m_k) block from ``d * offsets[k]`` (the pair kernels' layout).
    boxes : ndarray, (n_documents, 2, d)
        Per document the per-dimension minimum (``[:, 0]``) and maximum (``[:, 1]``).
    dtype : numpy dtype
    d : int
    """

    def __init__(self, documents, dtype=None):
        if isinstance(documents, np.ndarray):
            raise ValueError("documents must be a sequence of (frames, features) arrays; "
                             "for one stacked array use DtwLibrary.from_flat(flat, offsets)")
        documents = list(documents)
        if not documents:
            raise ValueError("documents is empty")
        dtype = common_dtype(*documents) if dtype is None else np.dtype(dtype)
        seqs = as_sequences(documents, dtype, "documents")
        offsets = np.zeros(len(seqs) + 1, dtype=np.int64)
        np.cumsum([len(s) for s in seqs], out=offsets[1:])
        self._setup(np.concatenate(seqs) if len(seqs) > 1 else seqs[0], offsets)

    @classmethod
    def from_flat(cls, flat, offsets, dtype=None) -> "DtwLibrary":
        """A library over ``flat`` (total_frames, d) split at ``offsets`` (n_documents + 1,).

        ``flat`` is used without a copy when it already has the dtype and is
        C-contiguous (e.g. a memory-mapped feature store); ``offsets`` must rise
        strictly (no empty document).  Rows outside ``[offsets[0], offsets[-1])``
        are ignored.
        """
        arr = np.asarray(flat)
        if dtype is None:
            dtype = np.float32 if arr.dtype == np.float32 else np.float64
        offsets = np.asarray(offsets)
        if offsets.ndim != 1 or len(offsets) < 2 or not np.issubdtype(offsets.dtype, np.integer):
            raise ValueError(f"offsets must be a 1-D integer array of n_documents + 1 >= 2 values, "
                             f"got shape {offsets.shape} of {offsets.dtype}")
        if offsets[0] < 0 or offsets[-1] > len(arr) or np.any(np.diff(offsets) <= 0):
            raise ValueError(f"offsets must rise strictly within the {len(arr)} rows of flat (no empty document)")
        arr = as_sequence(arr[offsets[0]:offsets[-1]], dtype, "flat")
        self = cls.__new__(cls)
        self._setup(arr, (offsets - offsets[0]).astype(np.int64))
        return self

    def _setup(self, flat, offsets):
        self.flat = flat.view()  # a view: marking it read-only leaves the caller's array alone
        self.flat.flags.writeable = False
        self.offsets = offsets
        self.lengths = np.diff(offsets)
        self.max_length = int(self.lengths.max())
        self.dtype = flat.dtype
        self.d = flat.shape[1]
        self.transposed = np.empty(flat.size, dtype=self.dtype)
        self.boxes = np.empty((len(self.lengths), 2, self.d), dtype=self.dtype)
        _transpose_and_box(flat, offsets, self.transposed, self.boxes)

    def __len__(self) -> int:
        return len(self.lengths)

    def sequence(self, k: int) -> np.ndarray:
        """Document ``k``, (m_k, d), a read-only view."""
        return self.flat[self.offsets[k]:self.offsets[k + 1]]

    @cached_property
    def packed(self) -> PackedDocuments:
        """The documents sorted by length and packed into SIMD lane batches (built on first use)."""
        return pack_documents([self.sequence(k) for k in range(len(self))], self.dtype)

    def query(self, query) -> np.ndarray:
        """``query`` validated as a (n, d) array of the library's dtype."""
        return as_sequence(query, self.dtype, "query", self.d)


def distances_to(query, documents, band: int | None = None, normalization: str = "none") -> np.ndarray:
    """DTW distance of one query to each document (n_documents,), on all cores.

    ``documents`` is a :class:`DtwLibrary` (nothing is repacked) or a sequence
    of arrays (:func:`app.core.dtw.batch.matrix.distances_to`).  The lanes kernel for
    ``"none"``/``"n_plus_m"``, the pair kernel for ``"path_length"``.
    """
    if not isinstance(documents, DtwLibrary):
        return _matrix.distances_to(query, documents, band, normalization)
    check_normalization(normalization)
    band = check_band(band)
    lib = documents
    q = lib.query(query)
    n = len(q)
    q_offsets = np.array([0, n], dtype=np.int64)
    if normalization == "path_length":
        out = np.empty((1, len(lib)), dtype=lib.dtype)
        _matrix._matrix_path_length(q, q_offsets, lib.transposed, lib.offsets * lib.d, lib.lengths,
                                    -1 if band is None else band, out)
        return out[0]
    packed = lib.packed
    n_batches = len(packed.members)
    if band is None:
        a = np.full((1, n_batches, LANES), NO_BAND, dtype=np.int64)
        b = a.copy()
    else:
        a = (band + np.maximum(0, n - packed.lengths))[None]
        b = (band + np.maximum(0, packed.lengths - n))[None]
    lanes_out = np.empty((1, n_batches, LANES), dtype=lib.dtype)
    _matrix._matrix_lanes(q, q_offsets, packed.flat, packed.offsets, packed.lengths, a, b,
                          np.zeros(n_batches, dtype=np.int64), np.arange(n_batches, dtype=np.int64), lanes_out)
    used = packed.members >= 0
    out = np.empty(len(lib), dtype=lib.dtype)
    out[packed.members[used]] = lanes_out[0][used]
    if normalization == "n_plus_m":
        out /= (n + lib.lengths).astype(lib.dtype)
    return out
