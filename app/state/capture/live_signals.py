"""The plotted values of a live stream: scrolling acceleration and pitch of the newest samples.

:func:`live_signals` turns the newest samples of a
:class:`~app.io.mtx.samples.SampleBlock` into the plotted values (local
acceleration, θ̃ from the acceleration direction, θ from the orientation, in
degrees; the core's :func:`~app.core.features.pitch_roll`).  Qt-free, so the
capture model and any live plot share it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core import rotations
from app.core.features import UP, pitch_roll


@dataclass(frozen=True)
class LiveSignals:
    """The plotted window of the newest samples.

    Attributes
    ----------
    times : (n,) float, seconds
        Relative to the newest sample (so the plot scrolls: the right edge is 0).
    acc : (n, D, 3) float, m/s²
    theta_tilde, theta : (n, D) float, degrees
        Pitch from the acceleration direction (eqs. 2-3) and from the orientation (eqs. 6-7).
    """

    times: np.ndarray
    acc: np.ndarray
    theta_tilde: np.ndarray
    theta: np.ndarray


def live_signals(block, rate: float) -> LiveSignals:
    """:class:`LiveSignals` of a :class:`~app.io.mtx.samples.SampleBlock` at ``rate`` Hz."""
    n, d = block.acc.shape[:2]
    times = (block.counter - (block.counter[-1] if n else 0)) / float(rate)
    acc = np.asarray(block.acc, dtype=float)
    norm = np.linalg.norm(acc, axis=2, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        a_hat = np.where(norm > 0, acc / norm, np.nan)
    tilde = np.degrees(pitch_roll(a_hat.reshape(-1, 3))[0]).reshape(n, d)
    quat = np.asarray(block.quat, dtype=float).reshape(-1, 4)
    g_hat = rotations.rotate_inverse(quat, UP) if len(quat) else np.zeros((0, 3))
    theta = np.degrees(pitch_roll(g_hat)[0]).reshape(n, d)
    return LiveSignals(times.astype(float), acc, tilde, theta)
