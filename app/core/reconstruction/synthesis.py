"""Pose synthesis: blend the best paths' poses, then refine them towards the measured units.

**Blend.** The poses at the ends of the best OLNG paths are averaged with
weights falling with the path score: every bone's rotation and the root's
tilt as rotations (:func:`~app.core.reconstruction.pose.blend_quaternions`),
root height, heading-frame velocity and the reference unit's heading offset as
numbers (the offset as an angle).

**Refine** (a local linear pose model, in the spirit of Tautges et al.'s local
prior).  Around the blend, each neighbour is a tangent vector of the pose
(rotation vectors of ``blend⁻¹ · pose`` per bone) and of its virtual units'
per-frame features.  The refined pose is ``blend ⊕ Σ α_k Δpose_k`` with the
coefficients α minimising::

    ‖Σ α_k Δf_k − (f_measured − f̄)‖²  +  λ ‖α‖²  +  μ ‖Σ α_k Δpose_k − Δpose_previous‖²

-- the control term (the body's virtual units should read what the real ones
read, to first order within the neighbours' span), a prior keeping the pose
near the neighbours, and smoothness towards the previous output.  A K×K
linear solve per frame: cheap enough for 100 Hz.  It can leave the span of
stored poses' *blend*, so it can go below the oracle; it cannot invent a pose
far from every neighbour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core import rotations
from app.core.reconstruction.pose import blend_quaternions


@dataclass(frozen=True)
class BlendedPose:
    """A pose in knowledge-base terms (before it is put on a skeleton).

    Attributes
    ----------
    local : (B, 4) bone dof rotations; tilt : (4,) root tilt; height : float, m;
    velocity : (3,) heading-frame root velocity, m/s; reference_yaw : float, rad
        (the reference unit's heading minus the root's).
    """

    local: np.ndarray
    tilt: np.ndarray
    height: float
    velocity: np.ndarray
    reference_yaw: float


def path_weights(score: np.ndarray, sharpness: float = 2.0) -> np.ndarray:
    """Blend weights ``(score_best / score)^sharpness`` (1 for the best path)."""
    score = np.maximum(np.asarray(score, dtype=float), 1e-9)
    return (score[0] / score) ** sharpness


def blend(kb, rows: np.ndarray, weights: np.ndarray, reference: int) -> BlendedPose:
    """The weighted blend of knowledge-base rows ``rows`` (``reference``: unit index in the KB)."""
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    yaw = kb.sensor_yaw[rows, reference]
    return BlendedPose(local=blend_quaternions(kb.local[rows], w), tilt=blend_quaternions(kb.root_tilt[rows], w),
                       height=float(w @ kb.root_height[rows]), velocity=w @ kb.root_velocity[rows],
                       reference_yaw=float(np.angle(w @ np.exp(1j * yaw))))


def _tangent(base: np.ndarray, quats: np.ndarray) -> np.ndarray:
    """(K, ..., 3) rotation vectors of ``base⁻¹ · quats`` (base (..., 4), quats (K, ..., 4))."""
    return rotations.rotation_vector(rotations.multiply(rotations.conjugate(base)[None], quats))


def _exp(base: np.ndarray, tangent: np.ndarray) -> np.ndarray:
    """``base · exp(tangent)`` for (..., 4) and (..., 3)."""
    angle = np.linalg.norm(tangent, axis=-1, keepdims=True)
    half = angle / 2
    with np.errstate(invalid="ignore", divide="ignore"):
        axis = np.where(angle > 1e-12, tangent / angle, 0.0)
    delta = np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)
    return rotations.multiply(base, delta)


class LocalRefiner:
    """The refinement of the module docstring, with a memory of the previous output (smoothness).

    Parameters
    ----------
    frame_features : (N, F) float
        Per-frame features of every knowledge-base row, already scaled (the
        control term's metric).
    rotating : (B,) bool
        Bones with rotation dofs (others are left alone).
    prior, smoothness : float
        λ and μ of the module docstring.
    """

    def __init__(self, frame_features: np.ndarray, rotating: np.ndarray, prior: float = 1.0,
                 smoothness: float = 0.5):
        self.features = frame_features
        self.rotating = np.asarray(rotating, dtype=bool)
        self.prior, self.smoothness = float(prior), float(smoothness)
        self._previous: np.ndarray | None = None  # (B, 4) local of the previous output

    def reset(self) -> None:
        self._previous = None

    def refine(self, kb, rows: np.ndarray, weights: np.ndarray, pose: BlendedPose,
               measured: np.ndarray) -> BlendedPose:
        """The refined pose; ``measured`` (F,) are the input frame's scaled features."""
        w = np.asarray(weights, dtype=float) / np.sum(weights)
        bones = self.rotating
        d_pose = _tangent(pose.local[bones], kb.local[rows][:, bones]).reshape(len(rows), -1)  # (K, 3B')
        f = self.features[rows]
        d_feat = f - w @ f
        target = measured - w @ f
        gram = d_feat @ d_feat.T + self.prior * np.eye(len(rows))
        rhs = d_feat @ target
        if self._previous is not None and self.smoothness > 0:
            prev = _tangent(pose.local[bones], self._previous[None, bones]).reshape(-1)
            gram += self.smoothness * (d_pose @ d_pose.T)
            rhs += self.smoothness * (d_pose @ prev)
        alpha = np.linalg.solve(gram, rhs)
        local = pose.local.copy()
        local[bones] = _exp(pose.local[bones], (alpha @ d_pose).reshape(-1, 3))
        self._previous = local
        return BlendedPose(local, pose.tilt, pose.height, pose.velocity, pose.reference_yaw)
