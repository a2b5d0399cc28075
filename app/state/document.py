"""What the window shows of one opened file, computed once, off the GUI thread.

A :class:`MotionDocument` bundles the motion read by :func:`app.io.loader.load_motion`
with everything the views need per frame, precomputed so that playback only
indexes arrays:

* the body as points and edges (the 41-marker drawing edges of
  ``resources/markersets/hdm05_41.toml`` for C3D, the ASF bone hierarchy for AMC),
* the sensors (virtual for mocap, real for an Xsens recording) and the end points
  of their coordinate triads; a marker file whose labels fit no sensor placements
  still opens, with its markers drawn, no sensors and a ``notice`` saying what the
  placements need (:mod:`app.io.placement_choice`),
* per sensor the plotted signals (:class:`~app.state.signals.SensorSignals`).

Nothing here imports Qt; documents are immutable and may be read from any thread.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from typing import TYPE_CHECKING
from functools import lru_cache
from pathlib import Path

import numpy as np

from app.core import rotations
from app.core.inertial import InertialRecording
from app.core.motion import MarkerMotion
from app.core.placements import PlacementSet
from app.core.skeleton import SkeletonMotion
from app.paths import resource
from app.state.signals import SensorSignals, signals_of

if TYPE_CHECKING:  # the readers and virtual sensors (scipy) load in the worker that reads the first file
    from app.io.loader import Motion

TRIAD_LENGTH_M = 0.12  # long enough to read at full-body zoom, short enough not to hide the limb


@dataclass(frozen=True)
class BodyGeometry:
    """Drawable body of a motion.

    Parameters
    ----------
    points : (T, N, 3) float, metres
        Marker or joint positions, NaN where missing.
    labels : tuple of str
        N point names.
    edges : (E, 2) int
        Pairs of point indices drawn as bones.
    """

    points: np.ndarray
    labels: tuple[str, ...]
    edges: np.ndarray


@dataclass(frozen=True)
class MotionDocument:
    """One opened file and its precomputed views (see the module docstring)."""

    path: Path
    motion: Motion
    sensors: InertialRecording | None  # None: a marker file no sensor placements fit
    body: BodyGeometry | None
    triads: np.ndarray | None  # (T, S, 4, 3): origin, then the ends of the x, y, z axes, metres
    signals: dict[str, SensorSignals]
    placements: PlacementSet | None = None  # what the virtual sensors were placed with
    notice: str = ""  # why there are no virtual sensors

    @property
    def rate(self) -> float:
        return self.motion.rate

    @property
    def n_frames(self) -> int:
        return self.motion.n_frames

    @property
    def kind(self) -> str:
        from app.io.loader import describe_kind

        return describe_kind(self.motion)

    @property
    def sensor_names(self) -> tuple[str, ...]:
        return self.sensors.names if self.sensors is not None else ()

    @property
    def is_inertial(self) -> bool:
        return isinstance(self.motion, InertialRecording)


MARKER_SETS = ("hdm05_41.toml", "vicon_segments.toml", "plug_in_gait.toml")


@lru_cache(maxsize=1)
def marker_edges_by_label() -> tuple[tuple[str, str], ...]:
    """The drawing edges of every known marker set (``resources/markersets``), by label; a file
    draws the edges whose two markers it has."""
    edges: dict[tuple[str, str], None] = {}
    for name in MARKER_SETS:
        data = tomllib.loads(resource("markersets", name).read_text(encoding="utf-8"))
        edges.update({(a, b): None for a, b in data["markerset"]["edges"]})
    return tuple(edges)


def body_of(motion: Motion) -> BodyGeometry | None:
    """Points and edges of a marker or skeleton motion, in metres; None for an inertial recording."""
    if isinstance(motion, MarkerMotion):
        motion = motion.in_units("m")
        index = {label: i for i, label in enumerate(motion.labels)}
        edges = [(index[a], index[b]) for a, b in marker_edges_by_label() if a in index and b in index]
        return BodyGeometry(np.asarray(motion.positions), motion.labels,
                            np.array(edges, dtype=np.int64).reshape(-1, 2))
    if isinstance(motion, SkeletonMotion):
        motion = motion.in_units("m")
        return BodyGeometry(np.asarray(motion.joint_positions), motion.labels,
                            np.asarray(motion.skeleton.edges).reshape(-1, 2))
    return None


def triads_of(sensors: InertialRecording) -> np.ndarray | None:
    """(T, S, 4, 3) triad points of recordings that know where their sensors are (virtual ones)."""
    if any(track.position is None for track in sensors.sensors):
        return None
    out = np.empty((sensors.n_frames, len(sensors.sensors), 4, 3))
    for s, track in enumerate(sensors.sensors):
        out[:, s, 0] = track.position
        for axis in range(3):
            unit = np.zeros(3)
            unit[axis] = TRIAD_LENGTH_M
            out[:, s, axis + 1] = track.position + rotations.rotate(track.quat, np.broadcast_to(unit, (len(track.quat), 3)))
    return out


def document_from_motion(path: str | Path, motion: Motion,
                         placements: PlacementSet | None = None) -> MotionDocument:
    """Build the document of an already loaded motion (virtual sensors for mocap).

    ``placements`` default: the built-in set the markers fit (HDM05 bones for a
    skeleton).  A marker file that fits none, or not the given set, opens
    without sensors and with a ``notice`` saying which markers are needed.
    """
    from app.io.errors import MotionFileError
    from app.io.loader import sensors_of
    from app.io.placement_choice import chosen_placements

    notice = ""
    try:
        sensors = sensors_of(motion, placements)
        placements = placements or chosen_placements(motion)
    except MotionFileError as exc:
        if not isinstance(motion, MarkerMotion):
            raise
        # the error line is cut to 300 characters for a terminal; the window can say what every set lacks
        from app.io.placement_choice import needs_message
        sensors = None
        problem = exc.problem
        if problem.startswith("its markers fit none"):
            problem = needs_message(motion.labels, [placements] if placements else None)
        notice = f"no virtual sensors: {problem}"
    body = body_of(motion)
    if sensors is None:
        return MotionDocument(path=Path(path), motion=motion, sensors=None, body=body, triads=None, signals={},
                              placements=placements, notice=notice)
    if body is not None and body.points.shape[0] != sensors.n_frames:  # never expected; guards the views
        raise ValueError(f"{path}: {body.points.shape[0]} body frames but {sensors.n_frames} sensor frames")
    return MotionDocument(path=Path(path), motion=motion, sensors=sensors, body=body,
                          triads=triads_of(sensors), signals=signals_of(sensors), placements=placements)


def load_document(path: str | Path) -> MotionDocument:
    """Read ``path`` (any format of :func:`load_motion`) into a document.

    Raises
    ------
    app.io.errors.MotionFileError
        Naming the file and the problem.
    """
    from app.io.loader import load_motion

    return document_from_motion(path, load_motion(path))
