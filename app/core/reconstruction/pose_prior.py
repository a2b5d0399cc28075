"""The kinematic refinement's pose prior: how far from the blend the neighbours say the pose may go, and how.

The prior of :class:`~app.core.reconstruction.kinematic_refine.KinematicRefiner`
is a quadratic form ``½ eᵀ P e`` in the refinement's unknowns ``e`` (the tangent
of the pose at the blend, one entry per bone dof, radians).  Its precision ``P``
comes from the blended neighbours: each neighbour ``k`` is a tangent ``e_k`` at
the blend with weight ``w_k``, and ``C = Σ_k w_k e_k e_kᵀ`` their second moment
about the blend.  With ``d_j = κ (√C_jj + floor)``:

* ``"diagonal"`` — ``P = diag(1 / d²)``: every dof held independently, by the
  neighbours' spread along it (the refinement's first prior).
* ``"covariance"`` — ``P = (D R_ρ D)⁻¹`` with ``D = diag(d)``, ``R`` the
  neighbours' correlation matrix ``C_ij / √(C_ii C_jj)`` and
  ``R_ρ = (1 − ρ) R + ρ I`` shrunk toward the identity (ρ = 1 is the diagonal
  prior exactly).  A Mahalanobis distance under the neighbours' local
  covariance, in the spirit of Chai & Hodgins (2005) and Tautges et al.'s
  (2011) kNN priors: the dofs the units observe move the ones they do not
  (thigh with shank, upper arm with forearm) the way the stored poses move
  together.  The shrinkage keeps it well conditioned with 30 dofs and a few
  dozen neighbours, and keeps the per-dof scale (and its floor) of the
  diagonal prior.
* ``"principal"`` — the same with ``R`` replaced by its ``axes`` leading
  principal axes plus a diagonal residual that keeps its unit diagonal
  (``R ≈ V Λ Vᵀ + diag(1 − diag(V Λ Vᵀ))``, a factor model): only the
  neighbours' main ways of moving couple the dofs, not the sampling noise of
  every pair.
* ``"limbs"`` — the covariance prior with couplings only between dofs that
  move the same units (``groups``: the root, the spine under both arms, each
  limb's chain): the thigh with the knee, the upper arm with the elbow, no
  pair across limbs, whose correlation among a few dozen neighbours is mostly
  chance.

Which neighbours: the blended paths' rows, optionally the best few more
(``kinematic_prior_neighbours``), and optionally each with the frames
``±reach`` and ``±reach/2`` of its own motion (:func:`temporal_rows`): then the
covariance also holds how each stored pose changes along its motion, the
direction a timing error of the blend lies in.
"""

from __future__ import annotations

import numpy as np

PRIOR_KINDS = ("diagonal", "covariance", "principal", "limbs")


def prior_precision(tangents: np.ndarray, weights: np.ndarray, scale: float, floor: float,
                    kind: str = "diagonal", shrinkage: float = 1.0, axes: int = 4,
                    groups: np.ndarray | None = None) -> np.ndarray:
    """The precision ``P`` of the module docstring.

    Parameters
    ----------
    tangents : (K, n) float
        The neighbours' tangents at the blend, per unknown dof (rad).
    weights : (K,) float
        Their weights (any positive scale).
    scale : float
        κ (multiplies the spread).
    floor : float
        Radians added to every dof's spread (a dof the neighbours agree on still moves).
    kind : {"diagonal", "covariance", "principal", "limbs"}
    shrinkage : float
        ρ in [0, 1] of the covariance and principal priors (1: the diagonal one).
    axes : int
        Principal axes of the ``"principal"`` prior.
    groups : (n,) int, optional
        Group of each dof for the ``"limbs"`` prior (required there).

    Returns
    -------
    (n, n) float, symmetric positive definite (rad⁻²).
    """
    if kind not in PRIOR_KINDS:
        raise ValueError(f"pose prior kind {kind!r}: expected one of {', '.join(PRIOR_KINDS)}")
    if not 0.0 <= shrinkage <= 1.0:
        raise ValueError(f"pose prior shrinkage {shrinkage!r}: expected a value in [0, 1]")
    w = np.asarray(weights, float) / np.sum(weights)
    e = np.asarray(tangents, float)
    if kind == "diagonal" or shrinkage >= 1.0:
        spread = np.sqrt(w @ (e * e))
        return np.diag(1.0 / (scale * (spread + floor)) ** 2)
    moment = (e * w[:, None]).T @ e  # (n, n) C
    spread = np.sqrt(np.diag(moment))
    inv = np.where(spread > 1e-12, 1.0 / np.maximum(spread, 1e-12), 0.0)
    corr = moment * inv[:, None] * inv[None, :]
    if kind == "principal":
        value, vector = np.linalg.eigh(corr)  # ascending
        top = vector[:, -axes:] * np.maximum(value[-axes:], 0.0)
        corr = top @ vector[:, -axes:].T
    if kind == "limbs":
        if groups is None:
            raise ValueError("pose prior kind 'limbs' needs the dofs' groups")
        corr *= np.asarray(groups)[:, None] == np.asarray(groups)[None, :]
    corr *= 1.0 - shrinkage
    # (1 − ρ)·1 + ρ (principal: + the residual), 1 for a dof none moves; the 1e-9 keeps ρ = 0 invertible
    corr[np.diag_indices_from(corr)] = 1.0 + 1e-9
    d = scale * (spread + floor)
    return np.linalg.inv(corr) / (d[:, None] * d[None, :])


def temporal_rows(motion: np.ndarray, rows: np.ndarray, weights: np.ndarray,
                  reach: int) -> tuple[np.ndarray, np.ndarray]:
    """``rows`` with the rows ``±reach`` and ``±reach // 2`` frames away in the same motion, each with its weight.

    Parameters
    ----------
    motion : (N,) int
        Motion of every knowledge-base row (a motion's rows consecutive).
    rows : (K,) int; weights : (K,) float
    reach : int
        Frames (0: ``rows`` unchanged).

    Returns
    -------
    (M,) int rows and (M,) float weights, ``rows`` first.
    """
    rows, weights = np.asarray(rows), np.asarray(weights, float)
    steps = sorted({0, reach, -reach, reach // 2, -(reach // 2)}, key=abs)
    cand = rows[None, :] + np.array(steps)[:, None]  # (steps, K), step 0 first
    inside = (cand >= 0) & (cand < len(motion))
    same = inside & (motion[np.clip(cand, 0, len(motion) - 1)] == motion[rows][None, :])
    return cand[same], np.broadcast_to(weights, cand.shape)[same]
