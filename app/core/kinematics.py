"""Forward kinematics of Acclaim (ASF/AMC) skeletons, vectorised over frames.

The Acclaim convention, written in the Z-up global frame in which
:class:`~app.core.skeleton.Skeleton` stores its rest pose:

* ``C_b`` = ``skeleton.axes[b]``: bone ``b``'s local axis frame at rest
  (local -> global);
* ``M_b``: the bone's dof rotation, expressed in its local axis frame.  The
  dofs are applied in the order the ASF lists them, each about a *fixed* local
  axis: ``dof rx ry rz`` gives ``M = Rz Ry Rx`` (``Rotation.from_euler("xyz")``);
* ``L_b = C_b M_b C_b^-1``: the same rotation expressed in global axes;
* ``G_b = G_parent(b) L_b`` with ``G`` of the root's parent the identity, so
  ``G_root = C_root M_root C_root^-1``;
* distal joint of ``b`` = distal joint of its parent (the root position for
  children of the root) ``+ G_b [directions[b] * lengths[b]]``;
* orientation of bone ``b``'s local frame, local -> global: ``G_b C_b``.  At
  the rest pose (all ``M = I``) it equals ``axes[b]``.

Because the rest pose is stored already rotated into Z up (``C' = A C`` and
``d' = A d`` for the Y-up to Z-up rotation ``A``, :data:`app.io.acclaim.asf.ASF_TO_ZUP`), the same formulas give
``A G_b A^-1`` and ``A p``: the Z-up version of the Y-up Acclaim result.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.skeleton import Skeleton

_AXIS_LETTERS = {"rx": "x", "ry": "y", "rz": "z"}
_AXIS_COLUMN = {"x": 1, "y": 2, "z": 3}


def rotation_sequence(dofs: Sequence[str]) -> str:
    """The scipy extrinsic Euler sequence (``"xz"``...) of a bone's rotation
    dofs, translations (``tx``...) left out."""
    return "".join(_AXIS_LETTERS[d] for d in dofs if d in _AXIS_LETTERS)


def dof_rotations(dofs: Sequence[str], angles: np.ndarray) -> Rotation:
    """``M``: rotation of (T, k) ``angles`` in radians about fixed local axes,
    applied in the order of ``dofs`` (k rotation dofs); identity when k = 0.
    The same as ``Rotation.from_euler(rotation_sequence(dofs), angles)``."""
    angles = np.asarray(angles, dtype=float)
    return Rotation.from_quat(_dof_quaternions(rotation_sequence(dofs), angles), scalar_first=True)


def _dof_quaternions(seq: str, angles: np.ndarray) -> np.ndarray:
    """(T, 4) ``(w, x, y, z)`` of fixed-axis rotations ``seq`` by (T, k) angles.

    Built from exact single-axis quaternions ``(cos a/2, sin a/2 e)`` because
    scipy 1.17's ``from_euler`` costs about 1 microsecond per rotation, which
    alone would make loading the HDM05 cuts (2 million bone-frames) take seconds.
    """
    if angles.ndim != 2 or angles.shape[1] != len(seq):
        raise ValueError(f"rotation dofs {seq or 'none'} need (T, {len(seq)}) angles, got {angles.shape}")
    out = np.zeros((angles.shape[0], 4))
    out[:, 0] = 1.0
    for k, axis in enumerate(seq):
        single = np.zeros_like(out)
        single[:, 0] = np.cos(angles[:, k] / 2)
        single[:, _AXIS_COLUMN[axis]] = np.sin(angles[:, k] / 2)
        out = single if k == 0 else _multiply(single, out)  # later dofs act after earlier ones
    return out


def _multiply(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton product ``q1 q2`` of (..., 4) ``(w, x, y, z)`` arrays (q2 acts first).

    Written out in numpy: scipy's ``Rotation.__mul__`` is about 20 times slower
    on (T,) stacks, and forward kinematics needs B of them per motion.
    """
    q1, q2 = np.broadcast_arrays(q1, q2)
    w1, x1, y1, z1 = q1[..., 0], q1[..., 1], q1[..., 2], q1[..., 3]
    w2, x2, y2, z2 = q2[..., 0], q2[..., 1], q2[..., 2], q2[..., 3]
    out = np.empty(q1.shape)
    out[..., 0] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    out[..., 1] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    out[..., 2] = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    out[..., 3] = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    return out


def _rotate(quat: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """(T, 3): the fixed (3,) ``vector`` rotated by (T, 4) unit quaternions,
    ``v + w t + u x t`` with ``t = 2 u x v`` and ``u`` the vector part
    (spelled out: np.cross has a large per-call overhead)."""
    w, ux, uy, uz = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    vx, vy, vz = vector
    tx, ty, tz = 2 * (uy * vz - uz * vy), 2 * (uz * vx - ux * vz), 2 * (ux * vy - uy * vx)
    out = np.empty((quat.shape[0], 3))
    out[:, 0] = vx + w * tx + uy * tz - uz * ty
    out[:, 1] = vy + w * ty + uz * tx - ux * tz
    out[:, 2] = vz + w * tz + ux * ty - uy * tx
    return out


def _conjugation_matrix(axis: np.ndarray) -> np.ndarray:
    """(4, 4) ``K`` with ``K @ m = C m C^-1`` for the unit quaternion ``C = axis``."""
    w, x, y, z = axis
    left = np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
    # right multiplication by C^-1 = (w, -x, -y, -z)
    right = np.array([[w, x, y, z], [-x, w, -z, y], [-y, z, w, -x], [-z, -y, x, w]])
    return left @ right


def forward_kinematics(skeleton: Skeleton, root_positions: np.ndarray, root_rotations: np.ndarray,
                       bone_dof_angles: Sequence[np.ndarray | None]) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions and bone orientations of every frame.

    Parameters
    ----------
    skeleton : Skeleton
        Rest pose in the Z-up global frame, lengths in metres.
    root_positions : (T, 3) float
        Root position per frame in the global frame, metres.
    root_rotations : (T, 4) float
        ``M_root`` per frame, ``(w, x, y, z)``: the root's dof rotation in its
        own axis frame (``axes[0]``).
    bone_dof_angles : sequence of B arrays
        Element ``b`` is (T, k_b) radians, the angles of bone ``b``'s rotation
        dofs in ``skeleton.dofs[b]`` order, or None for a bone without dofs.
        Element 0 (the root) is ignored: ``root_rotations`` drives the root.

    Returns
    -------
    joint_positions : (T, B, 3) float
        Distal end of each bone (index 0: the root position), metres.
    bone_orientations : (T, B, 4) float
        ``G_b C_b``, bone-local -> global, ``(w, x, y, z)`` with w >= 0.
    """
    root_positions = np.asarray(root_positions, dtype=float)
    if root_positions.ndim != 2 or root_positions.shape[1] != 3:
        raise ValueError(f"root positions must be (T, 3), got {root_positions.shape}")
    n_frames, n_bones = root_positions.shape[0], skeleton.n_bones
    if len(bone_dof_angles) != n_bones:
        raise ValueError(f"need dof angles for {n_bones} bones, got {len(bone_dof_angles)}")
    root_rotations = np.asarray(root_rotations, dtype=float)
    if root_rotations.shape != (n_frames, 4):
        raise ValueError(f"root rotations must be ({n_frames}, 4), got {root_rotations.shape}")
    axes = Rotation.from_quat(skeleton.axes, scalar_first=True).as_quat(scalar_first=True)  # unit C_b
    offsets = skeleton.directions * skeleton.lengths[:, None]

    positions = np.empty((n_frames, n_bones, 3))
    globals_ = np.empty((n_frames, n_bones, 4))  # G_b
    for b in range(n_bones):
        parent = skeleton.parents[b]
        if b == 0:  # unit length, so that the products below stay rotations
            dofs = root_rotations / np.linalg.norm(root_rotations, axis=1, keepdims=True)
        elif bone_dof_angles[b] is None:
            dofs = None
        else:
            seq = rotation_sequence(skeleton.dofs[b])
            dofs = _dof_quaternions(seq, np.asarray(bone_dof_angles[b], dtype=float))
        if dofs is None:  # L_b = I
            glob = np.tile([1.0, 0.0, 0.0, 0.0], (n_frames, 1)) if parent < 0 else globals_[:, parent]
        else:
            local = dofs @ _conjugation_matrix(axes[b]).T  # C M C^-1
            glob = local if parent < 0 else _multiply(globals_[:, parent], local)
        globals_[:, b] = glob
        start = root_positions if parent < 0 else positions[:, parent]
        # The root has zero length, so its distal end is the root position.
        positions[:, b] = start + _rotate(glob, offsets[b])
    frames = _multiply(globals_, axes[None])  # G_b C_b
    # Unit length (products drift by rounding only) and the canonical sign w >= 0.
    frames /= np.linalg.norm(frames, axis=-1, keepdims=True) * np.where(frames[..., :1] < 0, -1.0, 1.0)
    return positions, frames
