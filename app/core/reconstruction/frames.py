"""What a :class:`~app.core.reconstruction.reconstructor.Reconstructor` takes and gives per frame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SensorFrame:
    """One frame of the units: ``names`` (S,), ``acc`` (S, 3) m/s² local, ``quat`` (S, 4) unit -> global
    (NaN when a unit gives no orientation).  Extra units beyond the reconstructor's are ignored."""

    names: tuple[str, ...]
    acc: np.ndarray
    quat: np.ndarray


@dataclass(frozen=True)
class PoseResult:
    """The reconstructed pose of one frame.

    Attributes
    ----------
    local : (B, 4) float
        Bone dof rotations ``M_b`` (the root entry is ``root_rotation``).
    root_rotation : (4,) float
        ``M_root`` on the output skeleton (the AMC root rotation); without an
        output skeleton, the root's global orientation.
    root_position : (3,) float
        Metres, Z up; height from the neighbours, travel integrated.
    joints : (B, 3) float or None
        Joint positions on the output skeleton (None without one).
    confidence : float
        1 - score / threshold, clipped to [0, 1].
    similar : bool
        False: no similar motion in the library (score above the threshold).
    score : float
        The best path's mean distance over the frames it was followed
        (search-space distance; the threshold is on the same scale).
    nearest_row : int
        The single nearest knowledge-base row of this frame (no temporal model).
    blended : (B, 4) float
        ``local`` before the refinement.
    held_units : tuple of str
        Units whose values were missing in this frame and held at their last value.
    """

    local: np.ndarray
    root_rotation: np.ndarray
    root_position: np.ndarray
    joints: np.ndarray | None
    confidence: float
    similar: bool
    score: float
    nearest_row: int
    blended: np.ndarray
    held_units: tuple[str, ...] = field(default=())
