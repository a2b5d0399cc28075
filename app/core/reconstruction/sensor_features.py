"""The search features of a set of inertial units: what a frame of the knowledge base is found by.

Per unit and frame (the same function for the knowledge base's virtual sensors
and for live or simulated units, so both sides are computed alike):

* **orientation** (6 numbers): the unit's x and y axes expressed in the
  *reference heading frame*, i.e. ``R_z(-ψ_ref) · q`` with ``ψ_ref`` the
  heading of the reference unit (the hip when it is in the set, else the first
  unit).  Invariant to which way the performer faces, and it carries what the
  paper's ĝ carries (the z components are ĝ) plus each limb's heading relative
  to the body, which ĝ alone does not;
* **acceleration** (3 numbers): the local acceleration ``a`` in m/s², gravity
  included, as the accelerometer reads it.

A frame's search vector stacks these over a short causal window (``lags``,
frames back from the newest) and scales each kind by a weight over its spread
in the knowledge base (:class:`FeatureScaling`).  "Acceleration only" drops the
orientation block: what plain accelerometers (Tautges et al. 2011) give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core import rotations
from app.core.reconstruction.pose import heading_split, yaw_quaternion

ORIENTATION, ACCELERATION = slice(0, 6), slice(6, 9)
N_CHANNELS = 9


def frame_features(acc: np.ndarray, quat: np.ndarray, reference: int = 0) -> np.ndarray:
    """(T, S, 9) orientation (6) and acceleration (3) of S units per frame.

    Parameters
    ----------
    acc : (T, S, 3) float
        Local accelerations, m/s².
    quat : (T, S, 4) float
        Orientations unit -> global, ``(w, x, y, z)``; NaN for units without one.
    reference : int
        The unit whose heading defines the heading frame.
    """
    acc = np.asarray(acc, dtype=float)
    quat = np.asarray(quat, dtype=float)
    t, s = acc.shape[:2]
    yaw, _ = heading_split(quat[:, reference])
    turn = np.repeat(yaw_quaternion(-yaw)[:, None], s, axis=1)
    w, x, y, z = np.moveaxis(rotations.multiply(turn, quat), -1, 0)
    out = np.empty((t, s, N_CHANNELS))
    # the first two columns of the rotation matrix, written out (the per-frame live path calls this)
    out[..., 0], out[..., 1], out[..., 2] = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)
    out[..., 3], out[..., 4], out[..., 5] = 2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)
    out[..., ACCELERATION] = acc
    return out


@dataclass(frozen=True)
class FeatureScaling:
    """How per-frame features become one search vector.

    Attributes
    ----------
    lags : tuple of int
        Frames back from the newest frame that are stacked, e.g. ``(0, 10, 20)``.
    orientation_weight, acceleration_weight : float
        Weight of each kind after dividing by its spread (0 drops the kind).
    orientation_spread, acceleration_spread : float
        RMS deviation of each kind over the knowledge base (per channel).
    twist_weight : float
        Factor on the y-axis half of the orientation block: the axis a limb
        unit turns about its limb's own axis with (x runs along the limb), which a
        strap's rotation moves as much as a pose change does (1: as the x axis).
    """

    lags: tuple[int, ...] = (0, 10, 20)
    orientation_weight: float = 1.0
    acceleration_weight: float = 0.5
    orientation_spread: float = 1.0
    acceleration_spread: float = 1.0
    twist_weight: float = 1.0

    @property
    def channels(self) -> np.ndarray:
        """(9,) per-channel factors (orientation then acceleration)."""
        factors = np.empty(N_CHANNELS)
        factors[ORIENTATION] = self.orientation_weight / self.orientation_spread
        factors[3:6] *= self.twist_weight
        factors[ACCELERATION] = self.acceleration_weight / self.acceleration_spread
        return factors

    @property
    def used_channels(self) -> np.ndarray:
        """(9,) bool: channels with a non-zero weight (the rest are left out of the vector)."""
        return self.channels != 0

    @property
    def history(self) -> int:
        """Frames of history a search vector needs (the newest included)."""
        return max(self.lags) + 1

    def dimension(self, n_sensors: int) -> int:
        return len(self.lags) * n_sensors * int(self.used_channels.sum())


def spreads(features: np.ndarray) -> tuple[float, float]:
    """RMS deviation from the mean of the orientation and acceleration channels of (N, S, 9) features."""
    dev = features - features.mean(axis=0)
    return (float(np.sqrt(np.mean(dev[..., ORIENTATION] ** 2))),
            float(np.sqrt(np.mean(dev[..., ACCELERATION] ** 2))))


def window_vectors(features: np.ndarray, scaling: FeatureScaling, starts: np.ndarray | None = None) -> np.ndarray:
    """(T, D) search vectors of consecutive frames.

    Parameters
    ----------
    features : (T, S, 9) float
        From :func:`frame_features`.
    scaling : FeatureScaling
    starts : (T,) int, optional
        Index of the first frame of the motion each frame belongs to: lags
        reaching before it repeat that first frame (as a live stream does at
        its start).  Default: one motion.
    """
    t = features.shape[0]
    idx = np.arange(t)
    first = np.zeros(t, dtype=np.int64) if starts is None else np.asarray(starts)
    scaled = (features * scaling.channels)[..., scaling.used_channels].reshape(t, -1)
    return np.hstack([scaled[np.maximum(idx - lag, first)] for lag in scaling.lags])


class CausalWindow:
    """The newest search vector of a stream, one frame at a time (a ring of per-frame features)."""

    def __init__(self, scaling: FeatureScaling, n_sensors: int):
        self.scaling = scaling
        self._ring = np.zeros((scaling.history, n_sensors * int(scaling.used_channels.sum())))
        self._count = 0

    def reset(self) -> None:
        self._count = 0

    def push(self, features: np.ndarray) -> np.ndarray:
        """Add one frame's (S, 9) features; returns the (D,) search vector ending at it."""
        row = (features * self.scaling.channels)[..., self.scaling.used_channels].reshape(-1)
        h = self.scaling.history
        if self._count == 0:
            self._ring[:] = row  # before the first frame the stream "was" at its first frame
        self._ring[self._count % h] = row
        self._count += 1
        newest = self._count - 1
        return np.concatenate([self._ring[max(newest - lag, 0) % h] if newest - lag >= 0 else self._ring[0]
                               for lag in self.scaling.lags])
