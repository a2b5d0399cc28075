"""Quaternion helpers on top of :class:`scipy.spatial.transform.Rotation`.

scipy does the rotation algebra; these wrappers add the two things the motion
code needs everywhere: the project's ``(w, x, y, z)`` scalar-first convention,
and NaN rows (gaps) that pass through instead of raising.

Notation follows the paper: ``q[x]`` rotates a sensor-local vector into the
global frame, ``q̄[x]`` (:func:`rotate_inverse`) takes a global vector into the
sensor frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # scipy.spatial costs ~0.35 s to import: loaded on first use (keeps `xmodal --help` quick)
    from scipy.spatial.transform import Rotation


def valid_quaternions(quat: np.ndarray) -> np.ndarray:
    """(T,) bool: rows that are finite and not all zero."""
    quat = np.asarray(quat, dtype=float)
    finite = np.isfinite(quat).all(axis=-1)
    return finite & (np.abs(np.where(finite[..., None], quat, 0.0)).sum(axis=-1) > 0)


def to_rotation(quat: np.ndarray) -> tuple[Rotation, np.ndarray]:
    """scipy Rotation of the valid rows of (T, 4) ``quat`` and the validity mask.

    Invalid rows are replaced by the identity so shapes stay aligned; callers
    put NaN back with the mask.
    """
    quat = np.atleast_2d(np.asarray(quat, dtype=float))
    ok = valid_quaternions(quat)
    safe = np.where(ok[:, None], quat, np.array([1.0, 0.0, 0.0, 0.0]))
    from scipy.spatial.transform import Rotation
    return Rotation.from_quat(safe, scalar_first=True), ok


def from_rotation(rot: Rotation, ok: np.ndarray | None = None) -> np.ndarray:
    """(T, 4) ``(w, x, y, z)`` of ``rot`` with a non-negative scalar part,
    NaN rows where ``ok`` is False."""
    quat = np.atleast_2d(rot.as_quat(canonical=True, scalar_first=True))
    if ok is not None:
        quat = np.where(np.asarray(ok)[:, None], quat, np.nan)
    return quat


def rotate(quat: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``q[v]``: sensor-local (T, 3) vectors into the global frame."""
    rot, ok = to_rotation(quat)
    out = rot.apply(np.nan_to_num(np.atleast_2d(vectors)))
    return np.where((ok & np.isfinite(vectors).all(axis=-1))[:, None], out, np.nan)


def rotate_inverse(quat: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``q̄[v]``: global (T, 3) or (3,) vectors into the sensor frame."""
    vectors = np.asarray(vectors, dtype=float)
    rot, ok = to_rotation(quat)
    vec = np.broadcast_to(vectors, (len(rot), 3)) if vectors.ndim == 1 else vectors
    out = rot.inv().apply(np.nan_to_num(vec))
    return np.where((ok & np.isfinite(vec).all(axis=-1))[:, None], out, np.nan)


def multiply(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton product ``q1 ⊗ q2`` row by row (apply q2 first, then q1).

    Written out in numpy rather than through ``Rotation.__mul__``: it is the
    innermost operation of the virtual-sensor pipeline and ~20x faster this way
    for long takes; NaN rows propagate by themselves.
    """
    w1, x1, y1, z1 = np.moveaxis(np.asarray(q1, dtype=float), -1, 0)
    w2, x2, y2, z2 = np.moveaxis(np.asarray(q2, dtype=float), -1, 0)
    out = np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                    w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                    w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                    w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)
    return out * np.where(out[..., :1] < 0, -1.0, 1.0)  # canonical: non-negative scalar part


def rotation_vector(quat: np.ndarray) -> np.ndarray:
    """(..., 3) axis * angle (radians) of unit quaternions; NaN rows stay NaN."""
    quat = np.asarray(quat, dtype=float)
    sign = np.where(quat[..., :1] < 0, -1.0, 1.0)
    w = quat[..., 0] * sign[..., 0]
    v = quat[..., 1:] * sign
    s = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(s, w)
    # angle / sin(angle / 2), with its limit 2 for tiny rotations (avoids 0/0).
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-12, angle / s, 2.0)
    return v * scale[..., None]


def conjugate(quat: np.ndarray) -> np.ndarray:
    """``q̄`` for unit quaternions (NaN rows stay NaN)."""
    quat = np.asarray(quat, dtype=float)
    return quat * np.array([1.0, -1.0, -1.0, -1.0])


def from_matrices(matrices: np.ndarray) -> np.ndarray:
    """(T, 4) quaternions of (T, 3, 3) rotation matrices whose columns are the
    local axes in global coordinates; rows with NaN give NaN."""
    matrices = np.asarray(matrices, dtype=float)
    ok = np.isfinite(matrices).all(axis=(1, 2))
    safe = np.where(ok[:, None, None], matrices, np.eye(3))
    from scipy.spatial.transform import Rotation
    return from_rotation(Rotation.from_matrix(safe), ok)


def angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """(T,) rotation angle of ``q̄1 ⊗ q2`` in radians (NaN where undefined)."""
    r1, ok1 = to_rotation(q1)
    r2, ok2 = to_rotation(q2)
    angle = (r1.inv() * r2).magnitude()
    return np.where(ok1 & ok2, angle, np.nan)
