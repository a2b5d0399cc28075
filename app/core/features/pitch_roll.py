"""Pitch and roll of a sensor from an up direction in its frame (paper, eqs. 2-9).

The paper describes a sensor's attitude by two angles of an "up" direction
``d`` seen in the sensor's own frame:

* θ = arccos⟨d, e_x⟩ (pitch: the angle between the sensor's x axis and up),
* φ = arccos⟨d, e_y⟩ (roll: the same for the y axis).

Two directions serve as ``d``:

* â = a / ‖a‖, the normalised local acceleration (eq. 2), giving θ̃, φ̃
  (eqs. 3-5, v_â): exact at rest, corrupted by the motion's own acceleration;
* ĝ = q̄[(0, 0, 1)], the global up direction rotated into the sensor frame by
  the inverse orientation (eq. 6), giving θ, φ (eqs. 7-9, v_ĝ).

Every function here is array-level and shape-agnostic over the leading axes
(frames, sensors, ...), so a whole recording ``(T, 3)``, a block of device
samples ``(n, D, 3)`` and a single sample ``(3,)`` go through the same code.
This is the only place in the application where the formula is written.
"""

from __future__ import annotations

import numpy as np

from app.core import rotations

UP = np.array([0.0, 0.0, 1.0])
"""The global up direction e_z (unit vector of the global frame, dimensionless)."""


def pitch_roll(direction: np.ndarray) -> np.ndarray:
    """Pitch θ and roll φ of an up direction given in sensor coordinates.

    Parameters
    ----------
    direction : (..., 3) float
        Unit up direction in the sensor frame (â or ĝ), any leading axes.
        NaN entries (an undefined direction) give NaN angles.

    Returns
    -------
    (..., 2) float, radians in [0, π]
        ``[..., 0]`` = θ = arccos⟨d, e_x⟩, ``[..., 1]`` = φ = arccos⟨d, e_y⟩
        (eqs. 3-4 and 7-8). At rest with the sensor's x axis pointing up θ = 0;
        with it horizontal θ = π/2.
    """
    d = np.asarray(direction, dtype=float)
    if d.shape[-1:] != (3,):
        raise ValueError(f"pitch_roll needs directions of shape (..., 3), got {d.shape}")
    # rounding can push |d_i| a hair above 1, where arccos would give NaN
    return np.arccos(np.clip(d[..., :2], -1.0, 1.0))


def acceleration_direction(acc: np.ndarray) -> np.ndarray:
    """â = a / ‖a‖ (eq. 2).

    Parameters
    ----------
    acc : (..., 3) float, m/s², sensor frame

    Returns
    -------
    (..., 3) float, dimensionless
        Unit vectors; NaN where ‖a‖ = 0 or a is missing (NaN).
    """
    acc = np.asarray(acc, dtype=float)
    norm = np.linalg.norm(acc, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, acc / norm, np.nan)


def gravity_direction(quat: np.ndarray) -> np.ndarray:
    """ĝ = q̄[(0, 0, 1)] (eq. 6): global up seen in the sensor frame.

    Parameters
    ----------
    quat : (..., 4) float
        Orientations (w, x, y, z), sensor -> global.

    Returns
    -------
    (..., 3) float, dimensionless
        Unit vectors; NaN where the orientation is missing (NaN or zero).
    """
    quat = np.asarray(quat, dtype=float)
    lead = quat.shape[:-1]
    flat = quat.reshape(-1, 4)
    if not len(flat):  # scipy's Rotation refuses an empty stack
        return np.zeros(lead + (3,))
    return rotations.rotate_inverse(flat, UP).reshape(lead + (3,))
