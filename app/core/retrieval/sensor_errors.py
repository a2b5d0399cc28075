"""Sensor errors beyond the data sheet: soft-tissue wobble and residuals measured on a real recording.

* **Soft-tissue wobble** (:func:`wobble`). A strapped unit moves on the skin and
  muscle under it: a small rotation and displacement relative to the bone that
  changes over time.  Modelled as band-limited Gaussian noise (first-order
  low-pass, :func:`app.core.demo.noise.band_limited_noise`) of a stated RMS
  rotation (degrees) and RMS displacement (metres); the displacement is
  differentiated with the motion, so it shows in the accelerations as well.
* **Measured residuals** (:func:`measured_residuals`). On a real take recorded
  together with mocap (the Neura Sparse walk: Xsens MTw with Vicon) the real
  units are aligned to their virtual twins with the project's own alignment
  (:func:`app.core.alignment.estimate_time_offset`, ``estimate_mounting``,
  ``estimate_heading``); what constant offsets cannot explain -- the rotation
  between the real and the virtual unit over time, and the difference of their
  local accelerations -- is kept as a time series per sensor.
  :func:`apply_residual` replays such a series (from a random start, looped)
  on a simulated unit: real errors, not a model of them.

No library offers either; the wobble model is ours (its parameters are stated in
every report).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.alignment import apply_mounting, estimate_heading, estimate_mounting, estimate_time_offset, shift_onto
from app.core.demo.noise import band_limited_noise
from app.core.inertial import InertialRecording, SensorTrack


def wobble(rng: np.random.Generator, n: int, rate: float, rms_deg: float, rms_m: float,
           bandwidth_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """A soft-tissue wobble of ``n`` frames.

    Returns
    -------
    tilt : (n, 4) float
        Rotation nominal -> wobbling unit, ``(w, x, y, z)``; RMS angle ``rms_deg``.
    offset : (n, 3) float
        Displacement of the unit in its nominal frame, metres; RMS length ``rms_m``.
    """
    # three independent axes: the RMS of the 3-vector is sqrt(3) times the per-axis deviation
    rotvec = band_limited_noise(rng, n, np.radians(rms_deg) / np.sqrt(3), bandwidth_hz, rate)
    offset = band_limited_noise(rng, n, rms_m / np.sqrt(3), bandwidth_hz, rate)
    return Rotation.from_rotvec(rotvec).as_quat(canonical=True, scalar_first=True), offset


@dataclass(frozen=True, eq=False)  # compared and hashed by identity: it holds arrays
class Residual:
    """What a real unit does that its aligned virtual twin does not, over time.

    Attributes
    ----------
    rate : float
        Hz.
    rotvec : (T, 3) float
        Rotation real -> virtual unit frame, radians (rotation vector), mean removed.
    acc : (T, 3) float
        Real local acceleration minus the virtual one seen in the real unit's
        frame, m/s², mean removed.
    """

    rate: float
    rotvec: np.ndarray
    acc: np.ndarray

    @property
    def rms_deg(self) -> float:
        return float(np.degrees(np.sqrt(np.mean(np.sum(self.rotvec ** 2, axis=1)))))

    @property
    def acc_rms(self) -> float:
        return float(np.sqrt(np.mean(np.sum(self.acc ** 2, axis=1))))


def measured_residuals(real: InertialRecording, virtual: InertialRecording, *,
                       max_lag_s: float = 2.0) -> dict[str, Residual]:
    """Per shared sensor, the residual of the real units after aligning them to the virtual ones.

    The time offset comes from rate-of-turn cross-correlation, the constant
    mounting from ĝ and the constant heading as the mean rotation, exactly as
    :func:`app.core.comparison.align_recordings` does; frames where either side
    is missing are dropped.
    """
    names = [n for n in virtual.names if n in real.names]
    if not names:
        raise ValueError(f"{real.provenance.source} and {virtual.provenance.source} share no sensor names")
    real, virtual = real.select(names), virtual.select(names)
    offset = estimate_time_offset(real, virtual, signal_kind="gyr", max_lag_s=max_lag_s)
    on_virtual = shift_onto(real, virtual, offset.offset)
    out = {}
    for name in names:
        reference = virtual.sensor(name)
        mounting, _ = estimate_mounting(on_virtual.sensor(name), reference)
        aligned = apply_mounting(on_virtual.sensor(name), mounting)
        heading = np.broadcast_to(estimate_heading(aligned, reference), aligned.quat.shape)
        expected = rotations.multiply(heading, reference.quat)  # the virtual unit in the real global frame
        delta = rotations.multiply(rotations.conjugate(expected), aligned.quat)  # in the unit's frame
        ok = (np.isfinite(delta).all(axis=1) & np.isfinite(aligned.acc).all(axis=1)
              & np.isfinite(reference.acc).all(axis=1))
        rotvec = Rotation.from_quat(delta[ok], scalar_first=True).as_rotvec()
        # what the rotation residual does not already explain (apply_residual rotates the acceleration as well)
        acc = aligned.acc[ok] - rotations.rotate_inverse(delta[ok], reference.acc[ok])
        out[name] = Residual(virtual.rate, rotvec - rotvec.mean(axis=0), acc - acc.mean(axis=0))
    return out


def apply_residual(track: SensorTrack, rate: float, residual: Residual, scale: float,
                   rng: np.random.Generator) -> SensorTrack:
    """``track`` with ``scale`` times ``residual`` added, from a random start, looped to its length.

    The residual is resampled to ``rate`` first (linear); its rotation is
    applied in the unit's frame (``q ⊗ Δq``), its acceleration added to ``acc``.
    """
    if scale == 0.0:
        return track
    n_res = len(residual.rotvec)
    t = (np.arange(track.n_frames) / rate + rng.uniform(0.0, n_res / residual.rate)) * residual.rate
    i0 = np.floor(t).astype(np.int64) % n_res
    i1, w = (i0 + 1) % n_res, (t - np.floor(t))[:, None]
    rotvec = ((1 - w) * residual.rotvec[i0] + w * residual.rotvec[i1]) * scale
    acc = ((1 - w) * residual.acc[i0] + w * residual.acc[i1]) * scale
    dq = Rotation.from_rotvec(rotvec).as_quat(canonical=True, scalar_first=True)
    return replace(track, quat=rotations.multiply(track.quat, dq),
                   acc=rotations.rotate_inverse(dq, track.acc) + acc)
