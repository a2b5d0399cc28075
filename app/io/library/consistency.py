"""The one consistency check of a library's catalog against its feature stores, for readers and ``index``.

``query`` used to refuse a library that ``index`` then called "unchanged" (frames off by one,
overlapping segments), and let through what neither looked at (no segments at all, a label that is
not text, a stored rate of 1e6).  :func:`catalog_problem` and :func:`store_problem` are what both sides
run: a reader refuses with the problem (``library damaged: … run xmodal index again``) and ``index``
sets the damaged files aside and rebuilds from the sources, so whatever the reader detects the next
``index`` repairs.
"""

from __future__ import annotations

import math

import numpy as np

from app.io.limits import MAX_RATE_HZ


def catalog_problem(rate, documents, segments: dict[str, dict[int, tuple[int, int]]]) -> str | None:
    """What is wrong with the catalog alone (None when nothing): the rate, the fields of the documents,
    and documents without segments in a feature set the library holds."""
    if rate is not None and not (isinstance(rate, float) and math.isfinite(rate) and 0 < rate <= MAX_RATE_HZ):
        return f"the catalog's rate {rate!r} is not a sampling rate"
    for doc in documents:
        if not all(isinstance(getattr(doc, f), str) for f in ("path", "content_hash", "label", "actor", "format")):
            return f"document {doc.id} has a field that is not text"
        if not isinstance(doc.frames, int) or doc.frames < 0:
            return f"document {doc.id} has {doc.frames!r} frames"
    if documents and not any(segments.values()):
        return "the catalog lists documents but no segments of any feature set"
    held = [fs for fs, segs in segments.items() if segs]
    for doc in documents:
        if doc.frames > 0 and any(doc.id not in segments[fs] for fs in held):
            return f"document {doc.id} has no segment in every feature set"
    return None


def store_problem(feature_set: str, store: np.ndarray, documents, segments: dict[int, tuple[int, int]],
                  width: int | None = None) -> str | None:
    """What is wrong with ``store`` (T, d) against the catalog rows of ``feature_set`` (None when nothing):
    a width of 0 (or not ``width``), a segment outside the store or not as long as its document, two
    segments that overlap, values that are not numbers."""
    if store.ndim != 2 or store.shape[1] == 0 or (width is not None and store.shape[1] != width):
        return f"the {feature_set} feature store has {store.shape[1] if store.ndim == 2 else '?'} columns"
    frames = {doc.id: doc.frames for doc in documents}
    rows = []
    for doc_id, (start, stop) in segments.items():
        if doc_id not in frames:
            return f"the {feature_set} segments name a document the catalog does not list"
        if not (isinstance(start, int) and isinstance(stop, int) and 0 <= start <= stop <= len(store)):
            return f"a {feature_set} segment ({start!r}, {stop!r}) lies outside the store of {len(store)} rows"
        if stop - start != frames[doc_id]:
            return f"the {feature_set} feature store does not match the catalog"
        rows.append((start, stop))
    rows.sort()
    if any(b[0] < a[1] for a, b in zip(rows, rows[1:])):
        return f"two {feature_set} segments overlap"
    if not np.isfinite(store).all():
        return f"the {feature_set} feature store holds values that are not numbers"
    return None
