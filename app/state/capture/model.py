"""The capture state of one window: the connection, the live preview's sensors, the take being recorded.

The capture panel changes it; the plots (which follow the live stream during
the preview), the retrieval panel (the last take is a query), live recognition
and anything else subscribe to it.  Qt-free: see :mod:`app.state.observable`.

===============  ==============================================================
``state``        idle, connecting, connected, starting, recording, stopping, disconnecting
``connection``   the open :class:`~app.io.mtx.session.MtxSession` (or None after Disconnect)
``sensors``      the body places of the connected sensors, in bus order (tuple of str)
``take``         the folder being recorded into (str), or None when the take ended
``finished``     a :class:`TakeFinished` after a take was written
``lost``         the reason (str) the device was lost
===============  ==============================================================

:meth:`CaptureState.live_window` is how a listener reads the newest samples of
the stream (thread-safe, removes nothing), e.g. at its own 30 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.state.capture.live_signals import LiveSignals, live_signals
from app.state.observable import Observable

STATES = ("idle", "connecting", "connected", "starting", "recording", "stopping", "disconnecting")


@dataclass(frozen=True)
class TakeFinished:
    """A take was written to ``folder``; ``open_as_document`` False when it was recorded against the open file."""

    folder: str
    open_as_document: bool = True


class CaptureState(Observable):
    """Connection, sensors and take of one window (changed on the GUI thread)."""

    def __init__(self):
        super().__init__()
        self.state = "idle"
        self.connection = None
        self.sensors: tuple[str, ...] = ()
        self.take: str | None = None
        self.last_take: TakeFinished | None = None

    def set_state(self, state: str) -> None:
        if state not in STATES:
            raise ValueError(f"unknown capture state {state!r}")
        if state != self.state:
            self.state = state
            self.notify("state", state)

    def set_connection(self, connection, sensors=()) -> None:
        self.connection = connection
        self.sensors = tuple(sensors) if connection is not None else ()
        self.notify("connection", connection)
        self.notify("sensors", self.sensors)

    def set_sensors(self, sensors) -> None:
        sensors = tuple(sensors)
        if sensors != self.sensors:
            self.sensors = sensors
            self.notify("sensors", sensors)

    def set_take(self, folder: str | None) -> None:
        self.take = None if folder is None else str(folder)
        self.notify("take", self.take)

    def finish_take(self, finished: TakeFinished) -> None:
        self.take, self.last_take = None, finished
        self.notify("take", None)
        self.notify("finished", finished)

    def report_lost(self, reason: str) -> None:
        self.notify("lost", reason)

    @property
    def streaming(self) -> bool:
        """A device is connected and measuring (the live preview runs)."""
        return self.connection is not None and self.state not in ("idle", "connecting", "disconnecting")

    def live_window(self, seconds: float) -> LiveSignals | None:
        """The newest ``seconds`` of the stream as plotted signals, or None when nothing is streaming."""
        connection = self.connection
        if connection is None or getattr(connection, "buffer", None) is None:
            return None
        rate = connection.configuration.sample_rate_hz
        block = connection.buffer.snapshot(last=int(seconds * rate) + 1)
        return live_signals(block, rate) if block.n_samples else None
