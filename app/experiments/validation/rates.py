"""Why the rates of turn of Vicon segments and real gyros disagree: each suspect measured.

For every unit with a virtual counterpart, on one window and after the time
offset (rate-of-turn cross-correlation on that window):

* **units**: ratio of the RMS rate magnitudes (real / virtual);
* **lag**: the extra shift of the virtual rates (in frames) that minimises the
  vector error after the best rotation;
* **frame / sign / quaternion convention / local vs global**: the relative
  vector error ``RMS|R ω_real − ω_virtual| / RMS|ω_virtual|`` after the best
  constant rotation ``R`` (any proper rotation, so axis permutations and sign
  pairs are covered), for the virtual rates as computed (body frame), as global
  rates ``q[ω]``, and from the conjugated quaternions (the other convention);
* **the gyros themselves**: real gyro against the body rate of the real
  unit's own quaternions;
* **differentiation / bandwidth**: the error after a 2 Hz low-pass of both;
* **rigidity**: the error with the ĝ mounting, split into the rate about the
  vertical (which ĝ cannot see) and the horizontal rate, and the angle between
  the mounting fitted on ĝ and the one fitted on ω alone.

Low-pass: :func:`scipy.signal.butter` / :func:`scipy.signal.filtfilt`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.alignment import estimate_mounting, estimate_time_offset, shift_onto
from app.core.calibration import shared_names
from app.core.features.pitch_roll import gravity_direction
from app.core.inertial import InertialRecording
from app.core.virtual_sensors import body_rate


def _lowpass(x: np.ndarray, rate: float, cutoff_hz: float) -> np.ndarray:
    from scipy.signal import butter, filtfilt
    b, a = butter(2, cutoff_hz / (rate / 2))
    return filtfilt(b, a, np.nan_to_num(x), axis=0)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    """RMS |a - b| / RMS |b| over frames where both are finite."""
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    return float(np.sqrt(np.mean(np.sum((a[ok] - b[ok]) ** 2, axis=1)) / np.mean(np.sum(b[ok] ** 2, axis=1))))


def _best_rotation(source: np.ndarray, target: np.ndarray) -> tuple[Rotation, float]:
    ok = np.isfinite(source).all(axis=1) & np.isfinite(target).all(axis=1)
    rot, _ = Rotation.align_vectors(target[ok], source[ok])
    return rot, _relative(rot.apply(source[ok]), target[ok])


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(np.sum(np.square(x), axis=-1))))


def rates_of_turn(real: InertialRecording, virtual: InertialRecording, window: slice) -> list[dict]:
    """One row of measurements (see the module docstring) per shared body place."""
    names = shared_names(real, virtual)
    real, virtual = real.select(names), virtual.select(names)
    offset = estimate_time_offset(real, virtual, signal_kind="gyr", window=window).offset
    on_virtual = shift_onto(real, virtual, offset)
    rows = []
    for name in names:
        r, v = on_virtual.sensor(name), virtual.sensor(name)
        rate = virtual.rate
        g_r, g_v = np.array(r.gyr[window]), np.array(v.gyr[window])
        q_v = v.quat[window]
        m_up = Rotation.from_quat(estimate_mounting(r, v, frames=window)[0], scalar_first=True)
        rot_w, local = _best_rotation(g_r, g_v)
        lags = range(-5, 6)
        lag_err = [_best_rotation(g_r, np.roll(np.array(v.gyr), k, axis=0)[window])[1] for k in lags]
        up = gravity_direction(v.quat)[window]
        err = m_up.apply(np.nan_to_num(g_r)) - g_v
        vertical = (err * up).sum(axis=1)
        horizontal = err - vertical[:, None] * up
        rows.append({
            "name": name,
            "ratio": _rms(g_r) / _rms(g_v),
            "best_lag": int(list(lags)[int(np.argmin(lag_err))]),
            "with_up_mounting": _relative(m_up.apply(np.nan_to_num(g_r)), g_v),
            "local": local,
            "global": _best_rotation(g_r, rotations.rotate(q_v, g_v))[1],
            "conjugate": _best_rotation(g_r, body_rate(rotations.conjugate(v.quat), rate)[window])[1],
            "real_self": _relative(body_rate(r.quat, rate)[window], g_r),
            "lowpass_2hz": _best_rotation(_lowpass(g_r, rate, 2.0), _lowpass(g_v, rate, 2.0))[1],
            "vertical": float(np.sqrt(np.mean(vertical ** 2))) / _rms(g_v),
            "horizontal": _rms(horizontal) / _rms(g_v),
            "mounting_gap_deg": float(np.degrees((rot_w.inv() * m_up).magnitude())),
        })
    return rows


def rate_table(rows: list[dict]) -> list[str]:
    """Markdown of :func:`rates_of_turn`: relative errors in per cent."""
    lines = ["| unit | RMS ratio real/virtual | best extra lag (frames) | error, ĝ mounting (vertical / horizontal) "
             "| best rotation: body rates / global rates / conjugate quaternions | gyro vs own quaternion "
             "| best rotation, 2 Hz low-pass | ĝ fit vs ω fit (°) |",
             "|---|---|---|---|---|---|---|---|"]
    pct = lambda x: f"{100 * x:.0f} %"  # noqa: E731 - tiny local helper
    for r in rows:
        lines.append(f"| {r['name']} | {r['ratio']:.2f} | {r['best_lag']:+d} | {pct(r['with_up_mounting'])} "
                     f"({pct(r['vertical'])} / {pct(r['horizontal'])}) | {pct(r['local'])} / {pct(r['global'])} / "
                     f"{pct(r['conjugate'])} | {pct(r['real_self'])} | {pct(r['lowpass_2hz'])} "
                     f"| {r['mounting_gap_deg']:.1f} |")
    return lines


def lean_model(real: InertialRecording, virtual: InertialRecording, window: slice) -> list[dict]:
    """How much of the held-out Δθ/Δφ follows sustained horizontal acceleration (turns, speed changes).

    Two folds of ``window`` as in :func:`app.core.calibration.align_recordings`;
    on the fit half, Δθ and Δφ are regressed (least squares, with a constant)
    on the virtual sensor's horizontal acceleration low-passed at 1 Hz and
    expressed in the sensor frame; the fitted model is applied to the other
    half.  An orientation filter that takes part of a sustained acceleration
    for gravity leans by an amount proportional to it, so a large drop points
    at the inclination of the units (or of the Vicon segments) during turns.
    """
    from app.core.alignment import apply_mounting
    from app.core.features.pitch_roll import pitch_roll
    frames = range(virtual.n_frames)[window]
    middle = frames.start + len(frames) // 2
    halves = (slice(frames.start, middle), slice(middle, frames.stop))
    names = shared_names(real, virtual)
    pooled = {n: [[], [], [], []] for n in names}
    for fit, score in (halves, halves[::-1]):
        offset = estimate_time_offset(real.select(names), virtual.select(names), signal_kind="gyr",
                                      window=fit).offset
        on_virtual = shift_onto(real.select(names), virtual.select(names), offset)
        for name in names:
            r, v = on_virtual.sensor(name), virtual.sensor(name)
            aligned = apply_mounting(r, estimate_mounting(r, v, frames=fit)[0])
            theta_v, phi_v = pitch_roll(gravity_direction(v.quat)).T
            theta_r, phi_r = pitch_roll(gravity_direction(aligned.quat)).T
            horizontal = np.array(v.global_acc)
            horizontal[:, 2] = 0.0
            local = rotations.rotate_inverse(v.quat, _lowpass(horizontal, virtual.rate, 1.0))
            design = np.column_stack([local, np.ones(len(local))])
            for k, diff in enumerate((np.degrees(theta_r - theta_v), np.degrees(phi_r - phi_v))):
                ok = np.isfinite(diff[fit]) & np.isfinite(design[fit]).all(axis=1)
                coef, *_ = np.linalg.lstsq(design[fit][ok], diff[fit][ok], rcond=None)
                pooled[name][k].append(diff[score])
                pooled[name][2 + k].append(diff[score] - design[score] @ coef)
    rms = lambda parts: float(np.sqrt(np.nanmean(np.concatenate(parts) ** 2)))  # noqa: E731
    return [{"name": n, "theta": rms(p[0]), "phi": rms(p[1]), "theta_lean": rms(p[2]), "phi_lean": rms(p[3])}
            for n, p in pooled.items()]


def lean_table(rows: list[dict]) -> list[str]:
    """Markdown of :func:`lean_model`."""
    lines = ["| unit | held-out RMS Δθ / Δφ (°) | less the lean model fitted on the other half (°) |",
             "|---|---|---|"]
    lines += [f"| {r['name']} | {r['theta']:.2f} / {r['phi']:.2f} | {r['theta_lean']:.2f} / {r['phi_lean']:.2f} |"
              for r in rows]
    return lines
