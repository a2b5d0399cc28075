"""Aligning a real inertial recording with its virtual twin.

Real and virtual sensors can only be compared once two unknowns are known:

* the **time offset** between the two clocks, found by cross-correlating a
  frame-independent signal (acceleration magnitude, or rate-of-turn magnitude)
  summed over the sensors both recordings share;
* the constant **mounting rotation** ``M`` of every real sensor relative to its
  virtual twin: ``v_virtual = M[v_real]`` for any body-fixed vector.  The up
  direction ``ĝ``, the acceleration and the rate of turn all obey
  ``x_real = M̄[x_virtual]``, so ``M`` is the least-squares solution of Wahba's
  problem over the whole trial (:meth:`scipy.spatial.transform.Rotation.align_vectors`).

The global frames may also differ by a heading (both are Z up; Xsens' x axis
points north, the mocap lab's wherever it was calibrated).  Pitch and roll do not
depend on it; :func:`estimate_heading` finds it for overlaying orientations.

Sign convention of the offset: a real sample at time ``t`` (seconds from the
real recording's start) belongs to virtual time ``t + offset``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import resample, rotations
from app.core.features.pitch_roll import acceleration_direction, gravity_direction
from app.core.inertial import InertialRecording, SensorTrack


@dataclass(frozen=True)
class TimeOffset:
    """Result of :func:`estimate_time_offset`: ``offset`` in seconds and the
    peak normalised correlation ``score`` (1 = identical shape)."""

    offset: float
    score: float


def _magnitude(track: SensorTrack, which: str) -> np.ndarray:
    values = track.acc if which == "acc" else track.gyr
    return np.linalg.norm(values, axis=1)


def _standardise(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    if ok.sum() < 2:
        return np.zeros_like(x)
    x = np.where(ok, x - np.nanmean(x), 0.0)
    std = x[ok].std()
    return x / std if std > 0 else x


def _pearson_by_lag(window: np.ndarray, values: np.ndarray, lags: np.ndarray, signal) -> np.ndarray:
    """Pearson correlation of ``window`` and ``values`` over their overlap, for every lag of
    :func:`scipy.signal.correlation_lags` (window index ``l`` meets ``values[l - lag]``).

    Both sides are standardised on the overlap itself, so a stretch that merely moves more, or a
    short overlap at the edge, does not win (gaps count as zeros)."""
    b = np.where(np.isfinite(window), window, 0.0)
    a = np.where(np.isfinite(values), values, 0.0)
    n_v, n_r = len(b), len(a)
    cross = signal.correlate(b, a, mode="full", method="fft")
    cum = lambda x: np.concatenate([[0.0], np.cumsum(x)])  # noqa: E731 - tiny local helper
    sb, sbb, sa, saa = cum(b), cum(b * b), cum(a), cum(a * a)
    lo, hi = np.maximum(0, lags), np.minimum(n_v, n_r + lags)
    n = np.maximum(hi - lo, 1)
    mean_b, mean_a = (sb[hi] - sb[lo]) / n, (sa[hi - lags] - sa[lo - lags]) / n
    var_b = (sbb[hi] - sbb[lo]) / n - mean_b ** 2
    var_a = (saa[hi - lags] - saa[lo - lags]) / n - mean_a ** 2
    denom = np.sqrt(np.maximum(var_b, 0) * np.maximum(var_a, 0))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (cross / n - mean_a * mean_b) / denom
    return np.where(denom > 1e-12, r, 0.0)


def estimate_time_offset(real: InertialRecording, virtual: InertialRecording, *, signal_kind: str = "acc",
                         max_lag_s: float | None = None, sensors=None, window: slice | None = None) -> TimeOffset:
    """Time offset between two recordings by cross-correlation.

    Parameters
    ----------
    real, virtual : InertialRecording
        Resampled internally to the virtual recording's rate.
    signal_kind : {"acc", "gyr"}
        Correlate acceleration magnitudes or rate-of-turn magnitudes.
    max_lag_s : float, optional
        Search only offsets within ± this many seconds.
    sensors : sequence of str, optional
        Sensor names to use; default all names both recordings have.
    window : slice, optional
        Frames of ``virtual`` to match (a fit window); the offset is still
        relative to the start of the whole virtual recording.
    """
    from scipy import signal  # ~1 s to import: on first use, not at window start-up

    shift_s = 0.0
    if window is not None:
        window = range(virtual.n_frames)[window]
        if len(window) < 2:
            raise ValueError("the fit window holds fewer than two frames")
        shift_s = window.start / virtual.rate
        virtual = virtual[window.start:window.stop]
    rate = virtual.rate
    real = real.resample(rate)
    names = [n for n in (sensors or virtual.names) if n in real.names]
    if not names:
        raise ValueError(f"{real.provenance.source} and {virtual.provenance.source} share no sensor names")
    n_r, n_v = real.n_frames, virtual.n_frames
    lags = signal.correlation_lags(n_v, n_r, mode="full")
    # Normalise by the overlap so long offsets with little overlap do not win by chance.
    overlap = np.minimum(n_v, lags + n_r) - np.maximum(0, lags)
    total = np.zeros(n_r + n_v - 1)
    for name in names:
        a, b = _magnitude(real.sensor(name), signal_kind), _magnitude(virtual.sensor(name), signal_kind)
        if window is not None:  # a short fit window: a true correlation on each overlap
            total += _pearson_by_lag(b, a, lags, signal) * overlap
        else:
            total += signal.correlate(_standardise(b), _standardise(a), mode="full", method="fft")
    valid = overlap >= max(10, (0.5 if window is not None else 0.25) * min(n_r, n_v))
    if max_lag_s is not None:  # the bound is on the offset to the whole virtual recording
        valid &= np.abs(lags + shift_s * rate) <= max_lag_s * rate
    score = np.where(valid, total / np.maximum(overlap, 1) / len(names), -np.inf)
    best = int(np.argmax(score))
    shift = float(lags[best])
    if 0 < best < len(score) - 1 and np.isfinite(score[best - 1]) and np.isfinite(score[best + 1]):
        y0, y1, y2 = score[best - 1], score[best], score[best + 1]
        denom = y0 - 2 * y1 + y2
        if denom < 0:  # parabolic refinement to a fraction of a sample
            shift += 0.5 * (y0 - y2) / denom
    return TimeOffset(offset=shift / rate + shift_s, score=float(score[best]))


def shift_onto(real: InertialRecording, virtual: InertialRecording, offset: float) -> InertialRecording:
    """``real`` resampled onto ``virtual``'s time base (``offset`` as in
    :func:`estimate_time_offset`); frames outside the real recording are NaN."""
    out = []
    t_virtual = virtual.times
    for track in real.sensors:
        t_real = np.arange(track.n_frames) / real.rate + offset
        changes = {}
        for name in ("acc", "gyr", "mag"):
            changes[name] = resample.at_times(getattr(track, name), t_real, t_virtual)
        changes["quat"] = resample.slerp_at_times(track.quat, t_real, t_virtual)
        out.append(replace(track, counter=None, position=None, global_acc=None, **changes))
    return InertialRecording(sensors=tuple(out), rate=virtual.rate,
                             provenance=real.provenance.derived(time_offset_s=offset))


def _agreeing_rates(up_r, up_v, gyr_r, gyr_v, first: Rotation, scale: float, rounds: int = 3):
    """Rates of turn where real and virtual agree: the parts across each frame's own up direction
    (the rate about the vertical is where mocap segments and units disagree most) and, of those, the
    samples within a quarter of the median rate of the current fit (re-fitted ``rounds`` times)."""
    across_r = gyr_r - (gyr_r * up_r).sum(axis=1, keepdims=True) * up_r
    across_v = gyr_v - (gyr_v * up_v).sum(axis=1, keepdims=True) * up_v
    ok = np.isfinite(across_r).all(axis=1) & np.isfinite(across_v).all(axis=1)
    ok_up = np.isfinite(up_r).all(axis=1) & np.isfinite(up_v).all(axis=1)
    rot, keep = first, ok
    for _ in range(rounds):
        err = np.full(len(ok), np.inf)
        err[ok] = np.linalg.norm(rot.apply(across_r[ok]) - across_v[ok], axis=1)
        keep = err < 0.25 * scale
        if keep.sum() < 3:
            break
        rot, _ = Rotation.align_vectors(np.vstack([up_v[ok_up], across_v[keep] / scale]),
                                        np.vstack([up_r[ok_up], across_r[keep] / scale]))
    return across_r[keep] / scale, across_v[keep] / scale


def estimate_mounting(real: SensorTrack, virtual: SensorTrack, *, with_rates: bool | str = False,
                      frames=None) -> tuple[np.ndarray, float]:
    """Constant rotation ``M`` with ``x_virtual = M[x_real]`` for body-fixed vectors.

    Both tracks must be on the same time base (see :func:`shift_onto`).  Uses
    the up direction (from orientations when both have them, otherwise from
    the accelerations) and, if ``with_rates``, also the rates of turn scaled
    by their median magnitude (``with_rates="agreeing"``: only the rates across
    the up direction, and only where they agree with the ĝ fit, see
    :func:`_agreeing_rates`).

    ĝ alone is the default because it is exactly what pitch and roll depend
    on, and over a trial with varied postures it fixes all three degrees of
    freedom.  On the real Neura Sparse walk the rates of turn of the Vicon
    segments differ from the MTw gyros by 25-35 % RMS (shanks) to 56-69 %
    (thighs) even after the best rotation (the two frames do not move rigidly
    together: soft tissue, straps and the Vicon segments' axial rotation), and
    adding them does not improve held-out pitch/roll (docs/validation.md, 3).

    ``frames`` (a slice or boolean mask over the common time base) restricts
    the fit to a fit window, so agreement can be scored on other frames.

    Returns
    -------
    quat : (4,) float
        ``M`` as ``(w, x, y, z)``.
    rms_deg : float
        RMS angle between ``M[ĝ_real]`` and ``ĝ_virtual`` in degrees (fit quality).
    """
    if frames is not None:
        real, virtual = real.take(frames), virtual.take(frames)
    if real.has_orientation and virtual.has_orientation:
        up_r, up_v = gravity_direction(real.quat), gravity_direction(virtual.quat)
    else:
        up_r, up_v = acceleration_direction(real.acc), acceleration_direction(virtual.acc)
    vec_r, vec_v = [up_r], [up_v]
    gyr_scale = np.nanmedian(np.linalg.norm(virtual.gyr, axis=1)) if np.isfinite(virtual.gyr).any() else 0
    if with_rates == "agreeing" and gyr_scale and np.isfinite(real.gyr).any():
        ok = np.isfinite(up_r).all(axis=1) & np.isfinite(up_v).all(axis=1)
        if ok.sum() >= 3:
            first, _ = Rotation.align_vectors(up_v[ok], up_r[ok])
            more_r, more_v = _agreeing_rates(up_r, up_v, real.gyr, virtual.gyr, first, gyr_scale)
            vec_r.append(more_r)
            vec_v.append(more_v)
    elif with_rates and gyr_scale and np.isfinite(real.gyr).any():
        # Rates of turn fix the heading about the up axis that ĝ alone leaves weakly determined.
        vec_r.append(real.gyr / gyr_scale)
        vec_v.append(virtual.gyr / gyr_scale)
    a, b = np.vstack(vec_v), np.vstack(vec_r)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    if ok.sum() < 3:
        raise ValueError(f"sensor {real.name!r}: too few common valid samples to estimate the mounting")
    rot, _ = Rotation.align_vectors(a[ok], b[ok])
    ok_up = np.isfinite(up_r).all(axis=1) & np.isfinite(up_v).all(axis=1)
    err = np.arccos(np.clip((rot.apply(up_r[ok_up]) * up_v[ok_up]).sum(axis=1), -1, 1))
    quat = rot.as_quat(canonical=True, scalar_first=True)
    return quat, float(np.degrees(np.sqrt(np.mean(err ** 2))))


def apply_mounting(track: SensorTrack, mounting: np.ndarray) -> SensorTrack:
    """Express a real track in its virtual twin's frame: ``x → M[x]``, ``q → q ⊗ M̄``."""
    m = np.broadcast_to(np.asarray(mounting, dtype=float), track.quat.shape)
    rot = lambda v: rotations.rotate(m[: len(v)], v)  # noqa: E731 - tiny local helper
    return replace(track, acc=rot(track.acc), gyr=rot(track.gyr), mag=rot(track.mag),
                   quat=rotations.multiply(track.quat, rotations.conjugate(m)))


def estimate_heading(real: SensorTrack, virtual: SensorTrack) -> np.ndarray:
    """(4,) rotation ``W`` between global frames with ``q_real ≈ W ⊗ q_virtual``
    (after :func:`apply_mounting`), as the mean rotation over the trial."""
    r_real, ok_r = rotations.to_rotation(real.quat)
    r_virt, ok_v = rotations.to_rotation(virtual.quat)
    ok = ok_r & ok_v
    if not ok.any():
        raise ValueError(f"sensor {real.name!r}: no common orientation samples")
    return (r_real[ok] * r_virt[ok].inv()).mean().as_quat(canonical=True, scalar_first=True)
