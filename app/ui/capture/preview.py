"""The live view of a connected device: plots, sensor triads and counters at 30 Hz, before and while recording.

From Connect to Disconnect a 30 Hz ``QTimer`` (whatever the device rate) takes
the newest samples from the session's :class:`~app.io.mtx.buffer.SampleBuffer`
(``snapshot``: thread-safe, removes nothing) for the scrolling plots and
rotates one RGB triad per sensor on a reference pose in the window's 3D view.
While a :class:`~app.io.mtx.recorder.Recorder` is attached the same tick
drains the buffer into the recording (:meth:`Recorder.poll`).  The counters say
which numbers they show: in the preview everything since Connect (samples,
rate, dropped by the sample counter, corrupted frames), while recording those of
the take.  A port that vanishes is reported once through :attr:`LivePreview.lost`.

The open file's actors are hidden while the live figure is shown (its body
would stand in the way) and kept hidden when the scene shows them again, e.g.
when the take just recorded opens while the preview goes on; they come back at
Disconnect.
"""

from __future__ import annotations

import time

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import QLabel

from app.io.mtx.recorder import Recorder, RecorderStatus
from app.state.capture.live_signals import live_signals
from app.ui.view3d.sensor_figure import SensorFigure
from app.ui.capture.plots import WINDOW_S, LivePlots

LIVE_HZ = 30
LIVE_VIEW = (1, -1.2, 0.5)
LIVE_BOUNDS = (-0.6, 0.6, -0.6, 0.6, 0.0, 1.8)  # the reference pose, metres


class RateMeter:
    """Samples per second over the last full second."""

    def __init__(self, samples: int = 0):
        self._mark = (time.monotonic(), samples)
        self.rate_hz = 0.0

    def update(self, samples: int, now: float) -> float:
        mark_t, mark_n = self._mark
        if now - mark_t >= 1.0:
            self.rate_hz = (samples - mark_n) / (now - mark_t)
            self._mark = (now, samples)
        return self.rate_hz


def counters_text(status: RecorderStatus, recording: bool) -> str:
    """The counter line, saying whether it counts the take or everything since Connect."""
    numbers = (f"{status.samples} samples · {status.rate_hz:.0f} Hz · dropped {status.dropped} · "
               f"checksum errors {status.checksum_errors}")
    if recording:
        return f"● recording, this take: {status.elapsed_s:.1f} s · {numbers}"
    return f"preview, not recorded; since Connect: {status.elapsed_s:.1f} s · {numbers}"


class LivePreview(QObject):
    """Draws a connected session; ``lost(reason)`` when its port vanished (once per connection)."""

    lost = Signal(str)

    def __init__(self, plots: LivePlots, counters: QLabel, view3d=None, parent: QObject | None = None):
        super().__init__(parent)
        self.plots = plots
        self.counters = counters
        self.view3d = view3d
        self.timer = QTimer(self)
        self.timer.setInterval(round(1000 / LIVE_HZ))
        self.timer.timeout.connect(self.tick)
        self.session = None
        self.recorder: Recorder | None = None  # attached by the panel while recording
        self.figure: SensorFigure | None = None
        self.names: list[str] = []
        self.last_status: RecorderStatus | None = None  # of the recording
        self.preview_status: RecorderStatus | None = None  # since Connect
        self._hidden: dict[int, object] = {}
        self._lost = False
        self._connected_at = 0.0
        self._meter = RateMeter()
        if view3d is not None:
            view3d.session.motionChanged.connect(self._on_document_changed)

    # -- connection -----------------------------------------------------------------------------
    def begin(self, session, names) -> None:
        """Show ``session`` (measuring) from now on, its sensors named ``names`` in bus order."""
        self.session, self.recorder, self._lost = session, None, False
        self.last_status = self.preview_status = None
        self._connected_at = time.monotonic()
        self._meter = RateMeter(session.buffer.stats.samples)
        self.plots.clear()
        self.set_names(names)
        self.timer.start()

    def set_names(self, names) -> None:
        """New body places: plots and triads follow (the triads move to their places)."""
        self.names = list(names)
        self.plots.set_sensors(self.names)
        if self.session is not None and self.view3d is not None:
            if self.figure is not None:
                self.figure.remove()
            self.figure = SensorFigure(self.view3d.plotter, self.names)
            self._keep_hidden()
            self._aim_camera()
            self.view3d.render()

    def end(self) -> None:
        """Stop drawing and give the 3D view back to the open file."""
        self.timer.stop()
        self.session = self.recorder = None
        self._remove_figure()
        self.counters.setText("not connected")

    # -- the 30 Hz tick -------------------------------------------------------------------------
    def tick(self) -> None:
        session = self.session
        if session is None or session.buffer is None:
            return
        if self.recorder is not None:
            self.last_status = status = self.recorder.poll()  # drains the buffer into the take
        else:
            self.preview_status = status = self._preview_status()
        text = counters_text(status, self.recorder is not None)
        if self.recorder is not None and self.recorder.export_error:
            text += f"\nexports stopped: {self.recorder.export_error}; the raw log goes on"
        self.counters.setText(text)
        rate = session.configuration.sample_rate_hz
        block = session.buffer.snapshot(last=int(WINDOW_S * rate) + 1)
        if block.n_samples:
            self.plots.show(live_signals(block, rate))
            if self.figure is not None:
                self.figure.show(block.quat[-1])
                self._keep_hidden()
                self.view3d.render()
        if status.ended and not self._lost:
            self._lost = True
            self.lost.emit(status.ended)

    def _preview_status(self) -> RecorderStatus:
        session = self.session
        stats = session.buffer.stats
        now = time.monotonic()
        return RecorderStatus(now - self._connected_at, stats.samples, self._meter.update(stats.samples, now),
                              stats.dropped, session.reader.parser.stats.checksum_errors, session.ended)

    # -- 3D view --------------------------------------------------------------------------------
    def _keep_hidden(self) -> None:
        for actor in self.view3d.scene.actors.values():
            if actor.GetVisibility():
                actor.SetVisibility(False)
                self._hidden[id(actor)] = actor

    def _aim_camera(self) -> None:
        plotter = self.view3d.plotter
        plotter.view_vector(LIVE_VIEW, viewup=(0, 0, 1))
        plotter.reset_camera(bounds=LIVE_BOUNDS)

    def _on_document_changed(self) -> None:
        if self.figure is not None:  # a file opened while connected: the live figure keeps the view
            self._keep_hidden()
            self._aim_camera()
            self.view3d.render()

    def _remove_figure(self) -> None:
        if self.figure is None:
            return
        self.figure.remove()
        self.figure = None
        view, current = self.view3d, {id(a) for a in self.view3d.scene.actors.values()}
        for key, actor in self._hidden.items():
            if key in current:  # actors of a file closed meanwhile are gone
                actor.SetVisibility(True)
        self._hidden = {}
        if view.session.document is not None:
            view.scene.show_frame(view.session.frame, view.session.selection)  # its own visibility rules
            view.camera_preset("reset")
        view.render()
