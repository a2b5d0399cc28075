"""Simulated MTx recordings of a motion: the query side of the cross-modal benchmark.

The paper queries a mocap database with real Xsens MTx recordings. Where only
mocap exists (HDM05), a query is simulated from the motion's virtual sensors:

1. **Mounting error.** A strapped unit never sits exactly where the placement
   rule puts the virtual one. Per sensor, the unit is rotated within its nominal
   frame by ``angle_deg`` about a random axis and displaced by ``offset_m`` in a
   random direction (nominal sensor frame). The displaced origin is
   differentiated again (the same Savitzky-Golay filter as the virtual sensors),
   so the lever-arm accelerations ``α × r + ω × (ω × r)`` come out of the
   kinematics, not an approximation.
   With ``angle_uniform`` the angle is drawn uniformly in ``[-angle_deg,
   angle_deg]`` instead; ``along_m`` adds a displacement drawn uniformly in
   ``[-along_m, along_m]`` along the sensor's x axis (along the limb: the unit
   strapped higher or lower on the forearm or shank).
2. **Soft-tissue wobble** (``wobble_deg``, ``wobble_m``): a time-varying extra
   rotation and displacement (:func:`app.core.retrieval.sensor_errors.wobble`),
   differentiated with the motion.  The rate of turn ignores the wobble's own
   rate (no feature set uses the gyro).
3. **Rate.** Resampled to the MTx rate (100 Hz by default).
4. **Measured residuals** (``residuals``, ``residual_scale``): the real units'
   residuals against their virtual twins on a real take, replayed
   (:func:`app.core.retrieval.sensor_errors.apply_residual`); a sensor without a
   measured residual of its own takes the one named in ``residuals`` by
   :data:`RESIDUAL_STAND_INS`.
5. **Data-sheet noise.** :func:`app.core.demo.noise.simulate_unit` (noise,
   bias, saturation, orientation error of the MTx data sheet), exactly as the
   demo performer's units are simulated in :mod:`app.core.demo.generate`.

Gaps (NaN) are interpolated first: a device never sends NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.demo.noise import MtxNoiseModel, simulate_unit
from app.core.demo.sensors import EARTH_FIELD
from app.core.differentiation import SavitzkyGolay
from app.core.features.pipeline import fill_gaps
from app.core.inertial import InertialRecording, SensorTrack
from app.core.retrieval.sensor_errors import Residual, apply_residual, wobble
from app.core.virtual_sensors import GRAVITY


@dataclass(frozen=True)
class QuerySimulation:
    """How queries are simulated (stated in every benchmark output).

    Attributes
    ----------
    rate : float
        MTx output rate, Hz.
    angle_deg : float
        Mounting rotation per sensor, degrees, about a random axis.
    offset_m : float
        Mounting displacement per sensor, metres, in a random direction.
    noise : MtxNoiseModel
        The MTx data-sheet model (:mod:`app.core.demo.noise`).
    """

    rate: float = 100.0
    angle_deg: float = 5.0
    offset_m: float = 0.02
    noise: MtxNoiseModel = MtxNoiseModel()
    angle_uniform: bool = False
    along_m: float = 0.0
    wobble_deg: float = 0.0
    wobble_m: float = 0.0
    wobble_hz: float = 4.0
    residuals: tuple = ()  # ((sensor name, Residual), ...): hashable, so a setup can key a cache
    residual_scale: float = 0.0

    def describe(self) -> str:
        """One sentence for reports."""
        angle = (f"uniform in ±{self.angle_deg:g}°" if self.angle_uniform else f"{self.angle_deg:g}°")
        offset = f" and {100 * self.offset_m:g} cm in a random direction" if self.offset_m else ""
        parts = [f"simulated MTx: virtual sensors resampled to {self.rate:g} Hz, MTx data-sheet noise model "
                 f"(acc {self.noise.acc_noise_density} m/s²/√Hz, gyro {self.noise.gyr_noise_density_dps} °/s/√Hz, "
                 f"biases, {self.noise.dynamic_rms_deg}° RMS dynamic orientation error), and per sensor a random "
                 f"mounting rotation {angle} about a random axis{offset}"]
        if self.along_m:
            parts.append(f"placement along the limb uniform in ±{100 * self.along_m:g} cm")
        if self.wobble_deg or self.wobble_m:
            parts.append(f"soft-tissue wobble {self.wobble_deg:g}° and {1000 * self.wobble_m:g} mm RMS "
                         f"below {self.wobble_hz:g} Hz")
        if self.residual_scale and self.residuals:
            parts.append(f"{self.residual_scale:g} × the residuals measured on a real take "
                         f"({', '.join(name for name, _ in self.residuals)})")
        return "; ".join(parts)

    def residual_of(self, sensor: str) -> Residual | None:
        """The measured residual replayed on ``sensor`` (its own, or its stand-in's), if any."""
        table = dict(self.residuals)
        for name in (sensor, RESIDUAL_STAND_INS.get(sensor)):
            if name in table:
                return table[name]
        return next(iter(table.values()), None)


#: Sensors the real take has no unit for replay the residual of another body place.
RESIDUAL_STAND_INS = {"left_lower_arm": "left_lower_leg", "right_lower_arm": "right_lower_leg"}


def _filled(values: np.ndarray) -> np.ndarray:
    return fill_gaps(values)[0] if np.isfinite(values).any() else np.zeros_like(values)


def _filled_quat(quat: np.ndarray) -> np.ndarray:
    q = fill_gaps(quat)[0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def remounted(track: SensorTrack, rate: float, tilt: np.ndarray, offset: np.ndarray,
              differentiator: SavitzkyGolay = SavitzkyGolay()) -> SensorTrack:
    """A virtual sensor moved within its segment: rotated by ``tilt``, displaced by ``offset``.

    Parameters
    ----------
    track : SensorTrack
        A virtual sensor (with ``position``, metres).
    rate : float
        Its sampling rate, Hz.
    tilt : (4,) or (T, 4) float
        Rotation nominal -> mounted frame, ``(w, x, y, z)`` (per frame for a wobbling unit).
    offset : (3,) or (T, 3) float
        Displacement of the origin in the nominal sensor frame, metres.

    Returns
    -------
    SensorTrack
        acc, gyr, quat, position and global_acc of the displaced unit; ``mag``
        the unit earth field (:data:`app.core.demo.sensors.EARTH_FIELD`) in its frame.
    """
    quat = _filled_quat(track.quat)
    position = _filled(track.position) + rotations.rotate(quat, np.broadcast_to(offset, (len(quat), 3)))
    mounted = rotations.multiply(quat, np.broadcast_to(tilt, quat.shape))
    m = differentiator.apply(position, rate, deriv=2)
    gyr = rotations.rotate_inverse(np.broadcast_to(tilt, quat.shape), _filled(track.gyr))
    return replace(track, quat=mounted, position=position, global_acc=m,
                   acc=rotations.rotate_inverse(mounted, m + GRAVITY), gyr=gyr,
                   mag=rotations.rotate_inverse(mounted, EARTH_FIELD))


def _random_direction(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def simulate_mtx(virtual: InertialRecording, rng: np.random.Generator,
                 setup: QuerySimulation = QuerySimulation()) -> tuple[InertialRecording, dict]:
    """The recording a set of MTx units strapped to the performer would have made.

    Parameters
    ----------
    virtual : InertialRecording
        Virtual sensors of a mocap motion (:func:`app.core.virtual_sensors.virtual_sensors`).
    rng : numpy.random.Generator
        Draws mounting errors and noise.
    setup : QuerySimulation

    Returns
    -------
    recording : InertialRecording
        At ``setup.rate``, with noise; provenance ``kind="simulated MTx"``.
    mounting : dict of str to (tilt (4,), offset (3,) m)
        The mounting error drawn per sensor (ground truth).
    """
    tracks, mounting = [], {}
    for track in virtual.sensors:
        angle = rng.uniform(-setup.angle_deg, setup.angle_deg) if setup.angle_uniform else setup.angle_deg
        tilt = Rotation.from_rotvec(_random_direction(rng) * np.radians(angle))
        tilt_q = tilt.as_quat(canonical=True, scalar_first=True)
        offset = _random_direction(rng) * setup.offset_m
        if setup.along_m:
            offset = offset + np.array([rng.uniform(-setup.along_m, setup.along_m), 0.0, 0.0])
        mounting[track.name] = (tilt_q, offset)
        if setup.wobble_deg or setup.wobble_m:
            wobble_q, wobble_r = wobble(rng, track.n_frames, virtual.rate, setup.wobble_deg, setup.wobble_m,
                                        setup.wobble_hz)
            tracks.append(remounted(track, virtual.rate, rotations.multiply(np.broadcast_to(tilt_q, wobble_q.shape),
                                                                            wobble_q), offset + wobble_r))
        else:
            tracks.append(remounted(track, virtual.rate, tilt_q, offset))
    moved = replace(virtual, sensors=tuple(tracks)).resample(setup.rate)
    if setup.residual_scale and setup.residuals:
        moved = replace(moved, sensors=tuple(apply_residual(t, moved.rate, setup.residual_of(t.name),
                                                            setup.residual_scale, rng) for t in moved.sensors))
    measured = [simulate_unit(t, moved.times, moved.rate, rng, setup.noise)[0] for t in moved.sensors]
    out = replace(moved, sensors=tuple(measured),
                  provenance=virtual.provenance.derived(kind="simulated MTx", rate=setup.rate))
    return out, mounting
