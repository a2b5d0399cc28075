"""Skeleton-independent poses: per-bone dof rotations, root tilt, height and travel.

A reconstructed pose must be put on *another* skeleton (the performer's ASF)
than the one the knowledge base frame was recorded with, so poses are stored
the way ASF/AMC stores them: bone ``b``'s rotation ``M_b`` in its own ASF axis
frame (what the AMC dof angles mean, see :mod:`app.core.kinematics`).  Copying
``M_b`` between HDM05 actors is how AMC motions are retargeted.

From a :class:`~app.core.skeleton.SkeletonMotion` ``M_b`` follows from the
bone orientations ``O_b = G_b C_b`` alone: ``M_b = C_b⁻¹ C_p O_p⁻¹ O_b`` (``p``
the parent, ``C`` the rest axes), ``M_root = C_root⁻¹ O_root``... written out
in :func:`local_rotations`.

The root's rotation is split into the **heading** (a rotation about the
global Z axis) and the **tilt** (the rest), ``R_root = R_z(ψ) · tilt``
(swing-twist about global Z, :func:`heading_split`), so a pose is independent
of which way the performer faces.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.kinematics import forward_kinematics, rotation_sequence
from app.core.skeleton import Skeleton, SkeletonMotion

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def heading_split(quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split rotations into heading about global Z and a heading-free rest.

    Parameters
    ----------
    quat : (..., 4) float
        Local -> global ``(w, x, y, z)``.

    Returns
    -------
    yaw : (...,) float
        Heading angle ψ in radians, ``quat = R_z(ψ) · tilt``.
    tilt : (..., 4) float
        ``R_z(-ψ) · quat``; its rotation axis is horizontal.
    """
    quat = np.asarray(quat, dtype=float)
    yaw = 2.0 * np.arctan2(quat[..., 3], quat[..., 0])
    return yaw, rotations.multiply(yaw_quaternion(-yaw), quat)


def yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """(..., 4) rotations by ``yaw`` radians about global Z."""
    yaw = np.asarray(yaw, dtype=float)
    out = np.zeros(yaw.shape + (4,))
    out[..., 0], out[..., 3] = np.cos(yaw / 2), np.sin(yaw / 2)
    return out


def local_rotations(motion: SkeletonMotion) -> np.ndarray:
    """(T, B, 4) ``M_b``, each bone's dof rotation in its own ASF axis frame.

    Bones without rotation dofs come out as the identity (up to rounding);
    the root's entry is the root's ``M_root``, as in the AMC root line.
    """
    sk = motion.skeleton
    orient = motion.bone_orientations
    axes = np.broadcast_to(sk.axes, orient.shape)
    conj_axes = rotations.conjugate(axes)
    parents = np.where(sk.parents < 0, 0, sk.parents)
    # G_b = O_b C_b^-1; M_b = C_b^-1 G_p^-1 G_b C_b with G_p = O_p C_p^-1 (the identity for the root's parent)
    g = rotations.multiply(orient, conj_axes)
    g_parent = g[:, parents]
    g_parent[:, 0] = IDENTITY
    rel = rotations.multiply(rotations.conjugate(g_parent), g)
    return rotations.multiply(conj_axes, rotations.multiply(rel, axes))


def dof_angles(skeleton: Skeleton, local: np.ndarray) -> list[np.ndarray | None]:
    """AMC dof angles (radians) closest to (T, B, 4) rotations ``local``.

    Three-dof bones are an exact Euler decomposition in the ASF's dof order;
    a one-dof bone keeps the rotation's twist about its axis; a two-dof bone
    is decomposed with the missing axis applied first and that angle dropped
    (exact when the rotation lies in the bone's two-dof family, as stored and
    near-stored poses do).  Element 0 (the root) is None: the root is driven by
    ``root_rotations`` in :func:`pose_positions`.
    """
    out: list[np.ndarray | None] = [None]
    for b in range(1, skeleton.n_bones):
        seq = rotation_sequence(skeleton.dofs[b])
        if not seq:
            out.append(None)
            continue
        q = local[:, b]
        if len(seq) == 1:
            col = "xyz".index(seq) + 1
            out.append((2.0 * np.arctan2(q[:, col], q[:, 0]))[:, None])
            continue
        missing = "".join(a for a in "xyz" if a not in seq)
        full = seq if len(seq) == 3 else missing + seq
        angles = Rotation.from_quat(q, scalar_first=True).as_euler(full)
        out.append(angles if len(seq) == 3 else angles[:, 1:])
    return out


def pose_positions(skeleton: Skeleton, root_positions: np.ndarray, root_rotations: np.ndarray,
                   local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions and bone orientations of poses put on ``skeleton``.

    Parameters
    ----------
    root_positions : (T, 3) float, metres
    root_rotations : (T, 4) float
        The root's ``M_root`` (its dof rotation in its axis frame).
    local : (T, B, 4) float
        ``M_b`` per bone (entries of bones without dofs are ignored).

    Returns
    -------
    (T, B, 3) joint positions (m) and (T, B, 4) bone orientations, from the
    project's forward kinematics (:func:`app.core.kinematics.forward_kinematics`).
    """
    return forward_kinematics(skeleton, root_positions, root_rotations, dof_angles(skeleton, local))


def root_global(skeleton: Skeleton, root_local: np.ndarray) -> np.ndarray:
    """(T, 4) the root bone's global orientation ``O_root = C_root M_root`` (its axis frame)."""
    return rotations.multiply(np.broadcast_to(skeleton.axes[0], root_local.shape), root_local)


def root_local_from_global(skeleton: Skeleton, root_orientation: np.ndarray) -> np.ndarray:
    """(T, 4) ``M_root = C_root⁻¹ O_root``, the inverse of :func:`root_global`."""
    conj = rotations.conjugate(np.broadcast_to(skeleton.axes[0], root_orientation.shape))
    return rotations.multiply(conj, root_orientation)


def blend_quaternions(quats: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted average of rotations, as rotations.

    The sign of every quaternion is first made to agree with the
    highest-weight one (q and -q are one rotation), then the weighted sum is
    normalised.  For rotations within ~90° of each other this is the chordal
    L2 mean, equal to Markley's eigenvector mean to second order and to slerp
    at the midpoint for two equal weights.

    Parameters
    ----------
    quats : (K, ..., 4) float
    weights : (K,) float, non-negative, not all zero

    Returns
    -------
    (..., 4) float, unit, ``w >= 0``
    """
    quats = np.asarray(quats, dtype=float)
    weights = np.asarray(weights, dtype=float)
    ref = quats[int(np.argmax(weights))]
    sign = np.where(np.sum(quats * ref, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    total = np.tensordot(weights, quats * sign, axes=(0, 0))
    total /= np.linalg.norm(total, axis=-1, keepdims=True)
    return total * np.where(total[..., :1] < 0, -1.0, 1.0)


def heading_frame_positions(joints: np.ndarray, root_orientation: np.ndarray) -> np.ndarray:
    """(T, B, 3) joints relative to the root, with the root's heading removed.

    The frame in which poses are compared: root at the origin, facing the
    same way (root and heading aligned); the tilt of the pelvis still counts.
    """
    yaw, _ = heading_split(root_orientation)
    rel = joints - joints[:, :1]
    turn = yaw_quaternion(-yaw)
    flat = rotations.rotate(np.repeat(turn, rel.shape[1], axis=0), rel.reshape(-1, 3))
    return flat.reshape(rel.shape)
