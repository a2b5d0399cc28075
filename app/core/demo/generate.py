"""Synthetic takes: markers, simulated MTx recording and their ground truth.

:func:`generate_demo` makes the take xmodal opens on (no real data ships with
the application); :func:`generate_clip` makes single labelled clips for small
retrieval libraries and tests.  Everything is deterministic for a given seed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.demo.body import BodyModel, make_body
from app.core.demo.markers import MarkerLayout, marker_layout, marker_positions
from app.core.demo.motions import MOTION_CLASSES, make_movement
from app.core.demo.movement import Choreography, Movement
from app.core.demo.noise import COUNTER_MODULUS, MtxNoiseModel, UnitErrors, simulate_unit
from app.core.demo.sensors import SensorMount, sensor_mounts, stencil_poses, truth_tracks
from app.core.inertial import InertialRecording
from app.core.motion import MarkerMotion, Provenance
from app.core.rotations import from_rotation

DEMO_SEQUENCE = tuple(MOTION_CLASSES)
"""Motion classes of the demo take, in order (rotate_arms first)."""


@dataclass(frozen=True)
class LabelledSegment:
    """One motion clip inside a take, in seconds from the take's start.

    ``start_s``/``stop_s`` bound the clip (standing included); the performer
    moves only within ``active_start_s``/``active_stop_s``.
    """

    label: str
    start_s: float
    stop_s: float
    active_start_s: float
    active_stop_s: float


@dataclass(frozen=True, eq=False)
class SimulationDetails:
    """How the simulated recording deviates from the truth.

    Attributes
    ----------
    mounting : dict of str to (4,) float
        Per unit, the rotation of the real unit within its nominal sensor frame
        (nominal -> mounted, ``(w, x, y, z)``); identity without mounting error.
    time_offsets_s : dict of str to float
        Per unit, seconds by which its samples lag the mocap clock: sample i is
        taken at ``i / rate + offset``.
    errors : dict of str to UnitErrors
        Biases and orientation-error rotations that were drawn.
    noise_model : MtxNoiseModel
    counter_start : int
        Sample counter of the first sample.
    """

    mounting: Mapping[str, np.ndarray]
    time_offsets_s: Mapping[str, float]
    errors: Mapping[str, UnitErrors]
    noise_model: MtxNoiseModel
    counter_start: int


@dataclass(frozen=True, eq=False)
class DemoTake:
    """A synthetic take and everything known about it.

    Attributes
    ----------
    markers : MarkerMotion
        41 HDM05 markers, metres, at ``mocap_rate`` (120 Hz).
    inertial : InertialRecording
        The simulated MTx recording (noisy), five units, at ``rate`` (100 Hz).
    truth_mocap_rate, truth_inertial_rate : InertialRecording
        Noise-free sensor signals of the five nominal sensor frames (acc, gyr,
        mag, quat, position, global_acc) at the mocap and the inertial times.
    segments : tuple of LabelledSegment
    body : BodyModel
    layout : MarkerLayout
        Which segment each marker is fixed to, and where.
    mounts : tuple of SensorMount
    simulation : SimulationDetails
    choreography : Choreography
        The pose channels as a function of time (for evaluating at other times).
    seed : int
    """

    markers: MarkerMotion
    inertial: InertialRecording
    truth_mocap_rate: InertialRecording
    truth_inertial_rate: InertialRecording
    segments: tuple[LabelledSegment, ...]
    body: BodyModel
    layout: MarkerLayout
    mounts: tuple[SensorMount, ...]
    simulation: SimulationDetails
    choreography: Choreography
    seed: int


def _per_unit(value, names: Sequence[str], what: str) -> dict[str, float]:
    if isinstance(value, Mapping):
        return {n: float(value.get(n, 0.0)) for n in names}
    if np.ndim(value) == 0:
        return {n: float(value) for n in names}
    if len(value) != len(names):
        raise ValueError(f"{what}: give one value or one per sensor ({len(names)}), got {len(value)}")
    return {n: float(v) for n, v in zip(names, value)}


def _sample_times(duration: float, rate: float) -> np.ndarray:
    return np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate


def _simulate(choreo: Choreography, body: BodyModel, mounts, truth: InertialRecording,
              rng: np.random.Generator, noise: MtxNoiseModel, mounting_error_deg, time_offset_s,
              counter_start: int | None, provenance: Provenance) -> tuple[InertialRecording, SimulationDetails]:
    names = [m.name for m in mounts]
    angles = _per_unit(mounting_error_deg, names, "mounting_error_deg")
    offsets = _per_unit(time_offset_s, names, "time_offset_s")
    times = truth.times
    start = int(rng.integers(0, COUNTER_MODULUS)) if counter_start is None else int(counter_start)
    counter = (start + np.arange(truth.n_frames)) % COUNTER_MODULUS
    tracks, mounting, errors = [], {}, {}
    for k, mount in enumerate(mounts):
        axis = rng.normal(size=3)
        tilt = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.radians(angles[mount.name]))
        mounting[mount.name] = from_rotation(tilt)[0]
        clean = truth.sensor(mount.name)
        if angles[mount.name] != 0.0 or offsets[mount.name] != 0.0:
            actual = replace(mount, axes=mount.axes @ tilt.as_matrix())
            poses = stencil_poses(choreo.channels, body, times + offsets[mount.name])
            clean = truth_tracks(poses, body, [actual])[0]
        measured, errors[mount.name] = simulate_unit(clean, times + offsets[mount.name], truth.rate, rng, noise)
        tracks.append(replace(measured, counter=counter, device_id=f"0030{0x1A0 + k:04X}"))
    details = SimulationDetails(mounting, offsets, errors, noise, start)
    recording = InertialRecording(tuple(tracks), truth.rate, provenance.derived(kind="simulated MTx"))
    return recording, details


def generate_take(movements: Sequence[Movement], *, body: BodyModel, seed: int = 0, rate: float = 100.0,
                  mocap_rate: float = 120.0, noise: MtxNoiseModel = MtxNoiseModel(),
                  mounting_error_deg=0.0, time_offset_s=0.0, counter_start: int | None = None,
                  marker_noise_m: float = 0.0) -> DemoTake:
    """Markers, simulated recording and truth for ``movements`` played in order.

    Parameters
    ----------
    movements : sequence of Movement
    body : BodyModel
    seed : int
        Seeds the measurement errors (noise, biases, mounting directions).
    rate, mocap_rate : float
        Inertial and marker sampling rates, Hz.
    noise : MtxNoiseModel
        Use :data:`app.core.demo.noise.NOISE_FREE` for a clean recording.
    mounting_error_deg : float or sequence or mapping
        Rotation of each unit against its nominal frame, degrees, about a
        random axis (one value for all units or one per unit).
    time_offset_s : float or sequence or mapping
        Lag of each unit's samples behind the mocap clock, seconds.
    counter_start : int or None
        First sample counter (random if None); it wraps at 65536.
    marker_noise_m : float
        Standard deviation of white noise on marker positions, metres.
    """
    choreo = Choreography(tuple(movements))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))
    layout, mounts = marker_layout(body), sensor_mounts(body)
    labels = [m.label for m in movements]
    provenance = Provenance("synthetic demo", "synthetic", subject=f"demo performer (seed {seed})",
                            details={"seed": seed, "classes": tuple(labels), "body_scale": body.scale})
    mocap_times = _sample_times(choreo.duration, mocap_rate)
    poses = stencil_poses(choreo.channels, body, mocap_times)
    centre = type(poses)(poses.origins[:, 2], poses.rotations[:, 2])
    positions = marker_positions(centre, layout)
    if marker_noise_m > 0:
        positions = positions + rng.normal(0.0, marker_noise_m, size=positions.shape)
    markers = MarkerMotion(positions, layout.labels, mocap_rate, provenance.derived(kind="markers"))
    truth_mocap = InertialRecording(truth_tracks(poses, body, mounts), mocap_rate,
                                    provenance.derived(kind="truth"))
    inertial_poses = stencil_poses(choreo.channels, body, _sample_times(choreo.duration, rate))
    truth_inertial = InertialRecording(truth_tracks(inertial_poses, body, mounts), rate,
                                       provenance.derived(kind="truth"))
    recording, details = _simulate(choreo, body, mounts, truth_inertial, rng, noise, mounting_error_deg,
                                   time_offset_s, counter_start, provenance)
    segments = tuple(LabelledSegment(label, a, b, a + m.active[0], a + m.active[1])
                     for (label, a, b), m in zip(choreo.boundaries, movements))
    return DemoTake(markers, recording, truth_mocap, truth_inertial, segments, body, layout, mounts,
                    details, choreo, seed)


def _child_seeds(seed: int, n: int) -> list[int]:
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(n)]


def generate_clip(motion_class: str, *, seed: int = 0, actor_scale: float = 1.0, speed: float = 1.0,
                  rate: float = 100.0, duration: float | None = None, amplitude: float = 1.0,
                  **options) -> DemoTake:
    """One labelled clip of ``motion_class`` (a key of MOTION_CLASSES).

    ``rate`` is the inertial rate in Hz; ``options`` are passed to
    :func:`generate_take` (mocap_rate, noise, mounting_error_deg, ...).
    The performer's proportions vary with ``seed`` around ``actor_scale``.
    """
    body_seed, motion_seed = _child_seeds(seed, 2)
    body = make_body(actor_scale, seed=body_seed)
    movement = make_movement(motion_class, body, duration, speed=speed, amplitude=amplitude, seed=motion_seed)
    return generate_take([movement], body=body, seed=seed, rate=rate, **options)


def generate_demo(seed: int = 0, *, actor_scale: float = 1.0, rate: float = 100.0, **options) -> DemoTake:
    """The demo take: every motion class once, in :data:`DEMO_SEQUENCE` order
    (rotate_arms first), about 45 s; the sample counter wraps during the take.

    ``options`` are passed to :func:`generate_take`.
    """
    seeds = _child_seeds(seed, len(DEMO_SEQUENCE) + 2)
    body = make_body(actor_scale, seed=seeds[0])
    movements = [make_movement(name, body, seed=s) for name, s in zip(DEMO_SEQUENCE, seeds[2:])]
    if "counter_start" not in options:
        spare = int(np.random.default_rng(seeds[1]).integers(300, 1500))
        options["counter_start"] = COUNTER_MODULUS - spare
    return generate_take(movements, body=body, seed=seed, rate=rate, **options)


def generate_sequence(classes: Sequence[str], *, seconds: float = 5.0, seed: int = 0, **options) -> DemoTake:
    """One performer playing ``classes`` in order, ``seconds`` each (an unsegmented take, e.g. for excerpt search).

    ``options`` are passed to :func:`generate_take`.
    """
    body = make_body(1.0, seed=seed)
    movements = [make_movement(c, body, seconds, seed=seed + n) for n, c in enumerate(classes)]
    return generate_take(movements, body=body, seed=seed, **options)
