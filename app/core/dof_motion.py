"""A skeleton motion as the values that drive it: root translation, root rotation, bone dof angles.

What motion files store (AMC per dof, BVH per channel) and what
:func:`app.core.kinematics.forward_kinematics` takes, gathered in one object
so that the writers (:mod:`app.io.acclaim.amc_writer`, :mod:`app.io.bvh.writer`)
and the reconstruction's output share one description of a pose sequence.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.kinematics import dof_rotations, forward_kinematics, rotation_sequence
from app.core.motion import Provenance
from app.core.reconstruction.pose import dof_angles
from app.core.skeleton import Skeleton, SkeletonMotion


def euler_angles(quat: np.ndarray, seq: str, degrees: bool = False) -> np.ndarray:
    """(..., 3) Euler angles ``seq`` (scipy's: lower case extrinsic, upper case intrinsic) of (..., 4) ``(w, x, y, z)``.

    At gimbal lock scipy warns and sets the third angle to zero; the angles it
    returns still compose to the rotation, which is all a file needs, so the
    warning is silenced here.
    """
    quat = np.array(quat, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        angles = Rotation.from_quat(quat.reshape(-1, 4), scalar_first=True).as_euler(seq, degrees=degrees)
    return angles.reshape(quat.shape[:-1] + (len(seq),))


@dataclass(frozen=True, eq=False)
class DofMotion:
    """Per-frame dof values of a skeleton.

    Attributes
    ----------
    skeleton : Skeleton
    root_positions : (T, 3) float
        Root position, metres, the project's Z-up frame.
    root_rotations : (T, 4) float
        ``M_root``, the root's dof rotation in its ASF axis frame, ``(w, x, y, z)``.
    angles : list of B arrays or None
        Element ``b`` is (T, k_b) radians in ``skeleton.dofs[b]`` order, None for
        bones without rotation dofs; element 0 (the root) is None.
    rate : float
        Frames per second.
    """

    skeleton: Skeleton
    root_positions: np.ndarray
    root_rotations: np.ndarray
    angles: list
    rate: float

    def __post_init__(self):
        t = np.asarray(self.root_positions).shape[0]
        if np.asarray(self.root_positions).shape != (t, 3) or np.asarray(self.root_rotations).shape != (t, 4):
            raise ValueError(f"root positions (T, 3) and rotations (T, 4) expected, got "
                             f"{np.shape(self.root_positions)} and {np.shape(self.root_rotations)}")
        if len(self.angles) != self.skeleton.n_bones:
            raise ValueError(f"need dof angles for {self.skeleton.n_bones} bones, got {len(self.angles)}")
        for b, values in enumerate(self.angles[1:], start=1):
            k = len(rotation_sequence(self.skeleton.dofs[b]))
            if (values is None) != (k == 0) or (values is not None and np.shape(values) != (t, k)):
                raise ValueError(f"bone {self.skeleton.names[b]} has {k} rotation dofs; got angles of "
                                 f"shape {None if values is None else np.shape(values)}")

    @property
    def n_frames(self) -> int:
        return int(np.asarray(self.root_positions).shape[0])

    @classmethod
    def from_rotations(cls, skeleton: Skeleton, root_positions: np.ndarray, local: np.ndarray,
                       rate: float) -> "DofMotion":
        """From (T, B, 4) per-bone rotations ``M_b`` (entry 0: ``M_root``), e.g. reconstructed poses.

        Bones with fewer than three dofs keep the part of ``M_b`` their dofs can
        express (:func:`app.core.reconstruction.pose.dof_angles`); angles are
        unwrapped over time.
        """
        local = np.asarray(local, dtype=float)
        angles = [None if a is None else np.unwrap(a, axis=0) for a in dof_angles(skeleton, local)]
        return cls(skeleton, np.asarray(root_positions, dtype=float), local[:, 0].copy(), angles, float(rate))

    def root_angles(self) -> np.ndarray:
        """(T, k) radians: ``M_root`` as the root's rotation dofs (ASF root order), exact, each
        unwrapped over time (no jump of 360° where a turn passes ±180°, as animation tools want)."""
        seq = rotation_sequence(self.skeleton.dofs[0])
        if not seq:
            return np.zeros((self.n_frames, 0))
        return np.unwrap(euler_angles(self.root_rotations, seq), axis=0)

    def bone_rotations(self) -> np.ndarray:
        """(T, B, 4) ``M_b`` of the dof angles (identity for bones without dofs; entry 0 ``M_root``)."""
        out = np.zeros((self.n_frames, self.skeleton.n_bones, 4))
        out[..., 0] = 1.0
        out[:, 0] = self.root_rotations
        for b, values in enumerate(self.angles[1:], start=1):
            if values is not None:
                out[:, b] = dof_rotations(self.skeleton.dofs[b], values).as_quat(scalar_first=True)
        return out

    def forward(self) -> tuple[np.ndarray, np.ndarray]:
        """(T, B, 3) joint positions (m) and (T, B, 4) bone orientations (forward kinematics)."""
        return forward_kinematics(self.skeleton, self.root_positions, self.root_rotations, self.angles)

    def skeleton_motion(self, source: str = "reconstruction") -> SkeletonMotion:
        """The :class:`SkeletonMotion` these values drive."""
        positions, orientations = self.forward()
        return SkeletonMotion(self.skeleton, positions, orientations, self.rate,
                              Provenance(source=source, format="dof", subject=self.skeleton.provenance.subject))
