"""One sample of the live stream per tick, published to every view that follows it.

While a device streams, one clock (the capture panel's 30 Hz preview tick)
calls :meth:`CaptureState.sample_live <app.state.capture.model.CaptureState.sample_live>`
once per tick: it takes one :func:`take_snapshot` of the session's buffer
(thread-safe, removes nothing) and notifies ``live`` with it, so the capture
panel's plots and triads and the window's plots draw the same samples and the
buffer is read and converted once, not once per view.  Qt-free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.state.capture.live_signals import LiveSignals, live_signals

LIVE_WINDOW_S = 10.0  # seconds of the stream each snapshot holds (the longest any view shows)


@dataclass(frozen=True)
class LiveSnapshot:
    """The newest samples of the stream at one tick.

    Attributes
    ----------
    signals : LiveSignals
        The plotted values of the newest :data:`LIVE_WINDOW_S` seconds, times relative to the newest sample.
    orientation : (D, 4) float
        The newest orientation quaternion (w, x, y, z) of each of the D sensors, in bus order.
    """

    signals: LiveSignals
    orientation: np.ndarray


def take_snapshot(connection, seconds: float = LIVE_WINDOW_S) -> LiveSnapshot | None:
    """The newest ``seconds`` of ``connection``'s stream (an :class:`~app.io.mtx.session.MtxSession`),
    or None when it has no buffer or no sample yet."""
    buffer = getattr(connection, "buffer", None)
    if buffer is None:
        return None
    rate = connection.configuration.sample_rate_hz
    block = buffer.snapshot(last=int(seconds * rate) + 1)
    if not block.n_samples:
        return None
    return LiveSnapshot(live_signals(block, rate), np.asarray(block.quat[-1], dtype=float))
