"""The knowledge base: every frame of a motion library with its pose and its virtual sensors.

Built from skeleton motions (ASF/AMC) by :func:`build_knowledge_base`: each
motion is resampled to the knowledge base's rate, its virtual sensors are
computed with the project's :func:`app.core.virtual_sensors.virtual_sensors`
(the same placements the live units are strapped by), and per frame the pose
is stored skeleton-independently (:mod:`app.core.reconstruction.pose`):

* ``local`` -- (N, B, 4) dof rotation ``M_b`` of every bone (root entry unused),
* ``root_tilt`` -- (N, 4) the root's global orientation without its heading,
* ``root_height`` -- (N,) metres above the motion's lowest joint (floor),
* ``root_velocity`` -- (N, 3) root velocity in the heading frame, m/s,
* ``sensor_yaw`` -- (N, S) each unit's heading minus the root's, radians
  (turns a measured unit heading into the body's).

The search vectors are not stored: they depend on the sensor subset and
:class:`~app.core.reconstruction.sensor_features.FeatureScaling`, and are
computed from ``acc``/``quat`` in well under a second
(:meth:`KnowledgeBase.vectors`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from app.core.placements import PlacementSet
from app.core.reconstruction.pose import heading_split, local_rotations, root_global
from app.core.reconstruction.sensor_features import FeatureScaling, frame_features, spreads, window_vectors
from app.core.skeleton import SkeletonMotion
from app.core.virtual_sensors import virtual_sensors


class ReconstructionInputError(ValueError):
    """Input that does not fit the knowledge base (units, rate, skeleton); the message says what."""


@dataclass(frozen=True, eq=False)
class KnowledgeBase:
    """Frames of a motion library, with pose and virtual sensors (see the module docstring).

    ``motion[i]`` / ``frame[i]``: which motion and which frame of it row ``i``
    is; ``start[i]``: the row of that motion's first frame.
    """

    rate: float
    sensor_names: tuple[str, ...]
    bone_names: tuple[str, ...]
    bone_dofs: tuple[tuple[str, ...], ...]
    acc: np.ndarray
    quat: np.ndarray
    local: np.ndarray
    root_tilt: np.ndarray
    root_height: np.ndarray
    root_velocity: np.ndarray
    sensor_yaw: np.ndarray
    motion: np.ndarray
    frame: np.ndarray
    motion_names: tuple[str, ...]
    motion_labels: tuple[str, ...]
    motion_actors: tuple[str, ...]

    @property
    def n_frames(self) -> int:
        return int(self.acc.shape[0])

    @property
    def start(self) -> np.ndarray:
        return np.arange(self.n_frames) - self.frame

    def sensor_indices(self, names: Sequence[str]) -> list[int]:
        """Columns of ``names`` among :attr:`sensor_names`; ReconstructionInputError for unknown ones."""
        unknown = [n for n in names if n not in self.sensor_names]
        if unknown or not names:
            raise ReconstructionInputError(
                f"the knowledge base has the units {', '.join(self.sensor_names)}; "
                f"cannot use {', '.join(unknown) if unknown else 'no unit'}")
        return [self.sensor_names.index(n) for n in names]

    def features(self, names: Sequence[str]) -> np.ndarray:
        """(N, S', 9) per-frame features of the units ``names`` (reference: hip if present, else the first)."""
        cols = self.sensor_indices(names)
        return frame_features(self.acc[:, cols], self.quat[:, cols], reference_unit(names))

    def scaling(self, names: Sequence[str], lags=(0, 10, 20), orientation_weight=1.0,
                acceleration_weight=0.5, twist_weight=1.0) -> FeatureScaling:
        """A :class:`FeatureScaling` whose spreads are measured on this knowledge base."""
        spread_o, spread_a = spreads(self.features(names))
        return FeatureScaling(tuple(int(v) for v in lags), float(orientation_weight), float(acceleration_weight),
                              spread_o, spread_a, float(twist_weight))

    def vectors(self, names: Sequence[str], scaling: FeatureScaling) -> np.ndarray:
        """(N, D) search vectors of every frame (windows never reach into another motion)."""
        return window_vectors(self.features(names), scaling, self.start)

    def subset(self, rows: np.ndarray) -> "KnowledgeBase":
        """The knowledge base of whole motions ``rows`` selects (e.g. the frames of some actors)."""
        rows = np.asarray(rows)
        keep = np.unique(self.motion[rows])
        remap = -np.ones(len(self.motion_names), dtype=np.int64)
        remap[keep] = np.arange(len(keep))
        sel = np.isin(self.motion, keep)
        arrays = {name: getattr(self, name)[sel] for name in _ROW_ARRAYS}
        arrays["motion"] = remap[self.motion[sel]]
        pick = lambda values: tuple(values[i] for i in keep)  # noqa: E731
        return replace(self, **arrays, motion_names=pick(self.motion_names),
                       motion_labels=pick(self.motion_labels), motion_actors=pick(self.motion_actors))


_ROW_ARRAYS = ("acc", "quat", "local", "root_tilt", "root_height", "root_velocity", "sensor_yaw", "motion", "frame")


def reference_unit(names: Sequence[str]) -> int:
    """Index in ``names`` of the unit whose heading is the heading frame: the hip, else the first."""
    return list(names).index("hip") if "hip" in names else 0


def build_knowledge_base(motions: Sequence[SkeletonMotion], placements: PlacementSet, rate: float = 100.0,
                         labels: Sequence[str] | None = None, actors: Sequence[str] | None = None,
                         progress=None) -> KnowledgeBase:
    """The knowledge base of skeleton motions that all share one bone hierarchy.

    Parameters
    ----------
    motions : sequence of SkeletonMotion
        Library motions (any rate; resampled to ``rate``).
    placements : PlacementSet
        Bone placements of the units (e.g. the built-in HDM05 bones).
    rate : float
        Hz; the rate the input will arrive at.
    labels, actors : sequence of str, optional
        Class and actor of each motion (kept for the evaluation and the read-out).

    Raises
    ------
    ReconstructionInputError
        No motion, or motions of different bone hierarchies.
    """
    if not motions:
        raise ReconstructionInputError("the library has no skeleton motions to build a knowledge base from")
    names, dofs = motions[0].skeleton.names, motions[0].skeleton.dofs
    parts = []
    for n, motion in enumerate(motions):
        if motion.skeleton.names != names or motion.skeleton.dofs != dofs:
            raise ReconstructionInputError(f"{motion.provenance.source}: its skeleton's bones differ from "
                                           f"{motions[0].provenance.source}'s; one knowledge base needs one hierarchy")
        parts.append(_motion_rows(motion.in_units("m").resample(rate), placements))
        if progress is not None:
            progress(n + 1, len(motions), motion.provenance.source)
    arrays = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    arrays["motion"] = np.concatenate([np.full(len(p["frame"]), i) for i, p in enumerate(parts)])
    unknown = ["?"] * len(motions)
    return KnowledgeBase(rate=float(rate), sensor_names=placements.names, bone_names=names, bone_dofs=dofs,
                         motion_names=tuple(str(m.provenance.source) for m in motions),
                         motion_labels=tuple(labels or unknown), motion_actors=tuple(actors or unknown), **arrays)


def _motion_rows(motion: SkeletonMotion, placements: PlacementSet) -> dict[str, np.ndarray]:
    sensors = virtual_sensors(motion, placements)
    local = local_rotations(motion)
    yaw, tilt = heading_split(root_global(motion.skeleton, local[:, 0]))
    root = motion.joint_positions[:, 0]
    floor = motion.joint_positions[..., 2].min()
    velocity = np.gradient(root, 1.0 / motion.rate, axis=0) if motion.n_frames > 1 else np.zeros_like(root)
    c, s = np.cos(-yaw), np.sin(-yaw)
    heading_velocity = np.column_stack([c * velocity[:, 0] - s * velocity[:, 1],
                                        s * velocity[:, 0] + c * velocity[:, 1], velocity[:, 2]])
    quat = np.stack([t.quat for t in sensors.sensors], axis=1)
    sensor_yaw, _ = heading_split(quat)
    wrapped = np.angle(np.exp(1j * (sensor_yaw - yaw[:, None])))
    return {"acc": np.stack([t.acc for t in sensors.sensors], axis=1), "quat": quat, "local": local,
            "root_tilt": tilt, "root_height": root[:, 2] - floor, "root_velocity": heading_velocity,
            "sensor_yaw": wrapped, "frame": np.arange(motion.n_frames)}
