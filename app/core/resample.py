"""Resampling of sampled signals that may contain gaps (NaN).

Vectors are interpolated linearly; an output sample is NaN whenever one of the
two input samples it is interpolated from is NaN, so gaps never get filled in by
resampling.  Orientations use scipy's :class:`~scipy.spatial.transform.Slerp`
on each contiguous run of valid quaternions.
"""

from __future__ import annotations

import numpy as np


def _new_times(n: int, rate_in: float, rate_out: float) -> np.ndarray:
    duration = (n - 1) / rate_in if n > 0 else 0.0
    count = int(np.floor(duration * rate_out + 1e-9)) + 1 if n > 0 else 0
    return np.arange(count) / rate_out


def linear(values: np.ndarray, rate_in: float, rate_out: float) -> np.ndarray:
    """Resample ``values`` (T, ...) from ``rate_in`` to ``rate_out`` Hz.

    Returns
    -------
    (T', ...) float
        ``T' = floor((T - 1) * rate_out / rate_in) + 1`` samples starting at
        t = 0; NaN where a neighbouring input sample is NaN.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    return at_times(values, np.arange(n) / rate_in, _new_times(n, rate_in, rate_out))


def at_times(values: np.ndarray, t_in: np.ndarray, t_out: np.ndarray) -> np.ndarray:
    """Linear interpolation of (T, ...) ``values`` sampled at increasing
    ``t_in`` onto ``t_out`` (seconds).

    Output rows outside ``[t_in[0], t_in[-1]]`` or next to a NaN input are NaN;
    a time that hits an input sample exactly takes that sample.
    """
    values = np.asarray(values, dtype=float)
    t_in = np.asarray(t_in, dtype=float)
    t_out = np.asarray(t_out, dtype=float)
    out_shape = (t_out.size,) + values.shape[1:]
    if values.shape[0] == 0:
        return np.full(out_shape, np.nan)
    if values.shape[0] == 1:
        hit = np.abs(t_out - t_in[0]) < 1e-9
        return np.where(hit.reshape((-1,) + (1,) * (values.ndim - 1)), values[0], np.nan)
    step = np.median(np.diff(t_in))
    tol = 1e-6 * step
    hi = np.clip(np.searchsorted(t_in, t_out, side="left"), 1, t_in.size - 1)
    lo = hi - 1
    span = t_in[hi] - t_in[lo]
    w = (t_out - t_in[lo]) / span
    exact_hi = np.abs(t_out - t_in[hi]) <= tol
    exact_lo = np.abs(t_out - t_in[lo]) <= tol
    shape = (-1,) + (1,) * (values.ndim - 1)
    w = np.clip(w, 0.0, 1.0).reshape(shape)
    # An exact hit on an input sample must not be poisoned by a NaN neighbour.
    v_lo = np.where(exact_hi.reshape(shape), values[hi], values[lo])
    v_hi = np.where(exact_lo.reshape(shape), values[lo], values[hi])
    out = (1.0 - w) * v_lo + w * v_hi
    inside = (t_out >= t_in[0] - tol) & (t_out <= t_in[-1] + tol)
    return np.where(inside.reshape(shape), out, np.nan)


def valid_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous runs of True in a (T,) bool mask, as ``(start, stop)`` pairs."""
    mask = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return list(zip(starts.tolist(), stops.tolist()))


def slerp(quat: np.ndarray, rate_in: float, rate_out: float) -> np.ndarray:
    """Resample (T, 4) ``(w, x, y, z)`` quaternions with spherical interpolation.

    NaN quaternions stay gaps; every valid run is interpolated on its own.
    """
    n = np.asarray(quat).shape[0]
    return slerp_at_times(quat, np.arange(n) / rate_in, _new_times(n, rate_in, rate_out))


def slerp_at_times(quat: np.ndarray, t_in: np.ndarray, t_out: np.ndarray) -> np.ndarray:
    """Spherical interpolation of (T, 4) quaternions sampled at ``t_in`` onto
    ``t_out``; NaN outside each valid run of the input."""
    from scipy.spatial.transform import Rotation, Slerp  # on first use: keeps `xmodal --help` quick

    quat = np.asarray(quat, dtype=float)
    t_in = np.asarray(t_in, dtype=float)
    t_out = np.asarray(t_out, dtype=float)
    out = np.full((t_out.size, 4), np.nan)
    tol = 1e-6 * (np.median(np.diff(t_in)) if t_in.size > 1 else 1.0)
    valid = np.isfinite(quat).all(axis=1) & (np.abs(np.nan_to_num(quat)).sum(axis=1) > 0)
    for start, stop in valid_runs(valid):
        sel = (t_out >= t_in[start] - tol) & (t_out <= t_in[stop - 1] + tol)
        if not sel.any():
            continue
        rot = Rotation.from_quat(quat[start:stop], scalar_first=True)
        if stop - start == 1:
            out[sel] = rot.as_quat(scalar_first=True)[0]
            continue
        times = np.clip(t_out[sel], t_in[start], t_in[stop - 1])
        out[sel] = Slerp(t_in[start:stop], rot)(times).as_quat(scalar_first=True)
    return out
