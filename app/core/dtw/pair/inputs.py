"""Validation of DTW inputs and the meaning of the ``normalization`` choices."""

from __future__ import annotations

import numpy as np

#: How a DTW cost is turned into a ranking distance (see :func:`normalized`).
NORMALIZATIONS = ("none", "path_length", "n_plus_m")


def check_normalization(normalization: str) -> str:
    """Return ``normalization`` or raise ``ValueError`` naming the valid choices."""
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization must be one of {NORMALIZATIONS}, not {normalization!r}")
    return normalization


def check_band(band) -> int | None:
    """``None`` or a non-negative int radius in frames."""
    if band is None:
        return None
    if isinstance(band, bool) or int(band) != band or band < 0:
        raise ValueError(f"band must be None or a non-negative whole number of frames, not {band!r}")
    return int(band)


def common_dtype(*arrays) -> np.dtype:
    """float32 when every input is float32, else float64 (kernels compile once per dtype)."""
    if all(np.asarray(x).dtype == np.float32 for x in arrays):
        return np.dtype(np.float32)
    return np.dtype(np.float64)


def as_sequence(x, dtype, name: str = "sequence", d: int | None = None) -> np.ndarray:
    """A C-contiguous (T, d) array of ``dtype``; 1-D input is one feature per frame."""
    arr = np.asarray(x)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty (frames, features) array, got shape {arr.shape}")
    if d is not None and arr.shape[1] != d:
        raise ValueError(f"{name} has {arr.shape[1]} features per frame, expected {d}")
    arr = np.ascontiguousarray(arr, dtype=dtype)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values; fill or cut gaps before DTW")
    return arr


def as_sequences(xs, dtype, name: str = "documents", d: int | None = None) -> list[np.ndarray]:
    """A list of (T_k, d) arrays with one common d."""
    seqs = list(xs)
    if not seqs:
        raise ValueError(f"{name} is empty")
    first = as_sequence(seqs[0], dtype, f"{name}[0]", d)
    out = [first]
    for k, s in enumerate(seqs[1:], start=1):
        out.append(as_sequence(s, dtype, f"{name}[{k}]", first.shape[1]))
    return out


def divisor(normalization: str, n: int, m: int, path_length: int = 0) -> float:
    """What the accumulated cost is divided by for ``normalization``."""
    if normalization == "none":
        return 1.0
    if normalization == "n_plus_m":
        return float(n + m)
    return float(path_length)
