"""Comparing two inertial tracks of the same motion: one sensor's agreement.

Used to validate virtual sensors against real ones (docs/validation.md) and,
through :mod:`app.core.calibration`, by ``xmodal align`` and the calibration
view.  Both tracks are on one time base; a constant mounting rotation (fitted
on some frames, see :func:`app.core.alignment.estimate_mounting`) is removed
from ``other`` and the agreement is measured on the scored frames:

* RMS of Δθ and Δφ (pitch and roll from ĝ, degrees);
* the naive baseline: Δθ and Δφ without any mounting, less their mean over the
  scored frames (a constant offset fitted on the very frames it is scored on);
* the non-rigid residual: the RMS rotation no constant mounting and heading
  explain (degrees);
* the correlation of the local accelerations, axis by axis;
* the RMS difference of the rates of turn (rad/s, and relative to the
  reference's RMS rate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core import rotations
from app.core.alignment import apply_mounting, estimate_heading, estimate_mounting
from app.core.features.pitch_roll import gravity_direction, pitch_roll
from app.core.inertial import SensorTrack


@dataclass(frozen=True)
class SensorComparison:
    """Agreement of one sensor pair; angles in degrees, rates in rad/s.

    ``mounting_axis`` is the unit axis of the removed mounting rotation in the
    reference sensor's frame; ``mounting_change_deg`` how far the mountings of
    different fit windows (folds) lie apart (NaN with a single fit).
    """

    name: str
    rms_pitch_deg: float
    rms_roll_deg: float
    mounting_deg: float
    baseline_pitch_deg: float
    baseline_roll_deg: float
    spread_deg: float
    acc_correlation: tuple[float, float, float] | None = None
    gyr_rms: float = float("nan")
    gyr_relative: float = float("nan")
    mounting_axis: tuple[float, float, float] = (float("nan"),) * 3
    mounting_change_deg: float = float("nan")
    n_scored: int = 0


@dataclass(frozen=True)
class TrackErrors:
    """Per-frame differences of one sensor pair on the scored frames (pooled over folds by
    :func:`summarise`)."""

    pitch_deg: np.ndarray
    roll_deg: np.ndarray
    baseline_pitch_deg: np.ndarray
    baseline_roll_deg: np.ndarray
    residual_deg: np.ndarray
    acc: tuple[np.ndarray, np.ndarray]
    gyr: tuple[np.ndarray, np.ndarray]
    mounting: np.ndarray


def _frames(n: int, frames) -> np.ndarray:
    """Boolean mask of ``n`` frames from None (all), a slice, indices or a mask."""
    if frames is None:
        return np.ones(n, dtype=bool)
    mask = np.zeros(n, dtype=bool)
    mask[frames] = True
    return mask


def track_errors(reference: SensorTrack, other: SensorTrack, *, fit=None, score=None,
                 mounting: np.ndarray | None = None, with_rates: bool | str = False) -> TrackErrors:
    """Differences between ``other`` (mounting removed) and ``reference`` on the scored frames.

    Parameters
    ----------
    reference, other : SensorTrack
        The same T frames on one time base (``other`` is usually the real unit).
    fit, score : slice, index array or boolean mask, optional
        Frames the mounting is fitted on and frames that are scored (default: all).
    mounting : (4,) float, optional
        A mounting found elsewhere (e.g. on a calibration trial); then ``fit`` is unused.
    with_rates : bool
        Fit the mounting on ĝ and the rates of turn together.
    """
    n = reference.n_frames
    score_mask = _frames(n, score)
    if mounting is None:
        mounting, _ = estimate_mounting(other, reference, with_rates=with_rates, frames=_frames(n, fit))
    aligned = apply_mounting(other, mounting)
    ref, ali, raw = (t.take(score_mask) for t in (reference, aligned, other))
    theta_r, phi_r = pitch_roll(gravity_direction(ref.quat)).T
    theta_o, phi_o = pitch_roll(gravity_direction(ali.quat)).T
    theta_raw, phi_raw = pitch_roll(gravity_direction(raw.quat)).T
    base_t, base_p = np.degrees(theta_raw - theta_r), np.degrees(phi_raw - phi_r)
    with np.errstate(invalid="ignore"):
        base_t, base_p = base_t - np.nanmean(base_t), base_p - np.nanmean(base_p)
    # How rigidly the two frames move together: what constant mounting and heading rotations cannot
    # explain (the heading differs between an Xsens and a mocap world frame).
    heading = np.broadcast_to(estimate_heading(ali, ref), ali.quat.shape)
    residual = np.degrees(rotations.angle_between(rotations.multiply(heading, ref.quat), ali.quat))
    return TrackErrors(np.degrees(theta_o - theta_r), np.degrees(phi_o - phi_r), base_t, base_p, residual,
                       (ref.acc, ali.acc), (ref.gyr, ali.gyr), np.asarray(mounting, dtype=float))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(np.square(x)))) if np.isfinite(x).any() else float("nan")


def summarise(name: str, parts: list[TrackErrors]) -> SensorComparison:
    """One :class:`SensorComparison` from the scored frames of one or more fits (folds)."""
    cat = lambda get: np.concatenate([get(p) for p in parts])  # noqa: E731 - tiny local helper
    acc_r, acc_o = cat(lambda p: p.acc[0]), cat(lambda p: p.acc[1])
    ok = np.isfinite(acc_r).all(axis=1) & np.isfinite(acc_o).all(axis=1)
    corr = tuple(float(np.corrcoef(acc_r[ok, i], acc_o[ok, i])[0, 1]) if ok.sum() > 2 else float("nan")
                 for i in range(3))
    gyr_r, gyr_o = cat(lambda p: p.gyr[0]), cat(lambda p: p.gyr[1])
    ok = np.isfinite(gyr_r).all(axis=1) & np.isfinite(gyr_o).all(axis=1)
    gyr_rms = _rms(np.linalg.norm(gyr_o[ok] - gyr_r[ok], axis=1)) if ok.any() else float("nan")
    gyr_scale = _rms(np.linalg.norm(gyr_r[ok], axis=1)) if ok.any() else float("nan")
    first = parts[0].mounting
    angle = float(np.degrees(2 * np.arccos(min(1.0, abs(first[0])))))
    vec = rotations.rotation_vector(first[None])[0]
    axis = tuple(float(v) for v in vec / np.linalg.norm(vec)) if np.linalg.norm(vec) > 0 else (0.0, 0.0, 1.0)
    change = (max(float(np.degrees(rotations.angle_between(first[None], p.mounting[None])[0])) for p in parts[1:])
              if len(parts) > 1 else float("nan"))
    return SensorComparison(name, _rms(cat(lambda p: p.pitch_deg)), _rms(cat(lambda p: p.roll_deg)), angle,
                            _rms(cat(lambda p: p.baseline_pitch_deg)), _rms(cat(lambda p: p.baseline_roll_deg)),
                            _rms(cat(lambda p: p.residual_deg)), corr, gyr_rms,
                            gyr_rms / gyr_scale if gyr_scale else float("nan"), axis, change,
                            int(sum(np.isfinite(p.pitch_deg).sum() for p in parts)))


def compare_tracks(reference: SensorTrack, other: SensorTrack, *, fit=None, score=None,
                   with_rates: bool | str = False) -> SensorComparison:
    """θ/φ agreement of ``other`` with ``reference`` after removing their constant mounting rotation
    (fitted on ``fit``, scored on ``score``; both default to every frame)."""
    return summarise(reference.name, [track_errors(reference, other, fit=fit, score=score,
                                                   with_rates=with_rates)])


def markdown_table(rows: list[SensorComparison]) -> list[str]:
    """Markdown table of comparisons: θ/φ, baseline, mounting, residual, accelerations, rates of turn."""
    lines = ["| sensor | RMS Δθ (°) | RMS Δφ (°) | naive baseline Δθ / Δφ (°) | mounting (°, axis) "
             "| non-rigid residual (°) | r(a_x) r(a_y) r(a_z) | rate of turn RMS (rad/s, rel.) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        axis = " ".join(f"{v:+.2f}" for v in r.mounting_axis)
        acc = " ".join(f"{c:.2f}" for c in r.acc_correlation) if r.acc_correlation else "-"
        change = f" (folds {r.mounting_change_deg:.1f}° apart)" if np.isfinite(r.mounting_change_deg) else ""
        lines.append(f"| {r.name} | {r.rms_pitch_deg:.2f} | {r.rms_roll_deg:.2f} "
                     f"| {r.baseline_pitch_deg:.2f} / {r.baseline_roll_deg:.2f} "
                     f"| {r.mounting_deg:.1f} [{axis}]{change} | {r.spread_deg:.1f} | {acc} "
                     f"| {r.gyr_rms:.2f} ({r.gyr_relative:.0%}) |")
    return lines
