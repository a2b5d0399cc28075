"""Pose errors of a reconstruction against the truth, on the performer's own skeleton.

Both poses are put on the same skeleton (the held-out actor's ASF) with the
root at the origin and the heading removed (:func:`body_joints`): the root
position and the heading are aligned, the pelvis tilt is not (so its error
counts).  Conventions of the learned sparse-IMU papers (DIP, TransPose):

* **joint position error**: mean over joints of the Euclidean distance, m;
* **joint angle error**: mean over bones with rotation dofs (the root
  excluded) of the angle of ``M_true⁻¹ M_est``, the bone's rotation relative to
  its parent, radians;
* **jitter**: mean magnitude of the third time derivative of the joint
  positions (in the body frame), m/s³.
"""

from __future__ import annotations

import numpy as np

from app.core import rotations
from app.core.reconstruction.pose import pose_positions, root_local_from_global
from app.core.skeleton import Skeleton


def body_joints(skeleton: Skeleton, local: np.ndarray, tilt: np.ndarray) -> np.ndarray:
    """(T, B, 3) joints of poses on ``skeleton``, root at the origin, heading removed.

    Parameters
    ----------
    local : (T, B, 4) bone dof rotations (root entry ignored)
    tilt : (T, 4) the root's global orientation without heading
    """
    local = np.array(local, dtype=float)
    root = root_local_from_global(skeleton, np.asarray(tilt, dtype=float))
    local[:, 0] = root
    joints, _ = pose_positions(skeleton, np.zeros((len(local), 3)), root, local)
    return joints


def position_errors(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(T,) mean per-joint distance of (T, B, 3) arrays, in their unit."""
    return np.linalg.norm(estimate - truth, axis=-1).mean(axis=-1)


def angle_errors(estimate: np.ndarray, truth: np.ndarray, rotating: np.ndarray) -> np.ndarray:
    """(T,) mean angle (rad) between (T, B, 4) dof rotations over the bones ``rotating`` (B,) bool."""
    delta = rotations.multiply(rotations.conjugate(truth[:, rotating]), estimate[:, rotating])
    return (2.0 * np.arccos(np.clip(np.abs(delta[..., 0]), 0.0, 1.0))).mean(axis=-1)


def jitter(joints: np.ndarray, rate: float) -> float:
    """Mean |d³p/dt³| of (T, B, 3) joint positions over joints and frames, m/s³ (NaN for T < 4)."""
    if len(joints) < 4:
        return float("nan")
    jerk = np.diff(joints, n=3, axis=0) * rate ** 3
    return float(np.linalg.norm(jerk, axis=-1).mean())


def rotating_bones(dofs) -> np.ndarray:
    """(B,) bool: bones with rotation dofs, the root excluded."""
    mask = np.array([any(d.startswith("r") for d in bone) for bone in dofs])
    mask[0] = False
    return mask


def mean_pose(local: np.ndarray, tilt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The database's mean pose: per bone the chordal mean of its rotations, and of the root tilt.

    Returns (B, 4) local and (4,) tilt.
    """
    from app.core.reconstruction.pose import blend_quaternions

    weights = np.ones(len(local))
    return blend_quaternions(local, weights), blend_quaternions(tilt, weights)


def nearest_poses(candidates: np.ndarray, queries: np.ndarray, chunk: int = 256) -> np.ndarray:
    """(Q,) index of the candidate closest to each query in stacked joint positions (L2 over all joints).

    Parameters
    ----------
    candidates : (N, B, 3); queries : (Q, B, 3)
    """
    cand = candidates.reshape(len(candidates), -1)
    norms = (cand ** 2).sum(axis=1)
    out = np.empty(len(queries), dtype=np.int64)
    flat = queries.reshape(len(queries), -1)
    for start in range(0, len(flat), chunk):
        block = flat[start:start + chunk]
        out[start:start + chunk] = np.argmin(norms[None, :] - 2.0 * block @ cand.T, axis=1)
    return out
