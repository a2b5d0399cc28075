"""The plotted values of a live stream: scrolling acceleration and pitch of the newest samples.

:func:`live_signals` turns the newest samples of a
:class:`~app.io.mtx.samples.SampleBlock` into the plotted values (local
acceleration, θ̃/φ̃ from the acceleration direction, θ/φ from the orientation,
in degrees): the core's per-sample features
(:func:`~app.core.features.pipeline.sample_features`, the same the library and
the live recogniser start from), unfiltered.  Qt-free, so the capture model and
any live plot share it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.features.pipeline import sample_features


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
    phi_tilde, phi : (n, D) float, degrees
        Roll, the same two ways.
    """

    times: np.ndarray
    acc: np.ndarray
    theta_tilde: np.ndarray
    theta: np.ndarray
    phi_tilde: np.ndarray
    phi: np.ndarray


def live_signals(block, rate: float) -> LiveSignals:
    """:class:`LiveSignals` of a :class:`~app.io.mtx.samples.SampleBlock` at ``rate`` Hz."""
    n, d = block.acc.shape[:2]
    times = (block.counter - (block.counter[-1] if n else 0)) / float(rate)
    acc = np.asarray(block.acc, dtype=float)
    # sample_features' columns are [pitch, roll] per sensor: (n, 2 D) -> (n, D, 2)
    tilde = np.degrees(sample_features("ahat", acc).reshape(n, d, 2))
    grav = np.degrees(sample_features("ghat", acc, block.quat).reshape(n, d, 2))
    return LiveSignals(times.astype(float), acc, tilde[..., 0], grav[..., 0], tilde[..., 1], grav[..., 1])
