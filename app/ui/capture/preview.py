"""The live view of a connected device: plots, sensor triads and counters at 30 Hz, before and while recording.

From Connect to Disconnect a 30 Hz ``QTimer`` (whatever the device rate; the capture state's ``live_rate``, which
the live reconstruction lowers while it draws the body) is the
one clock of the live views: each tick takes one snapshot of the session's
:class:`~app.io.mtx.buffer.SampleBuffer` through
:meth:`CaptureState.sample_live <app.state.capture.model.CaptureState.sample_live>`,
which publishes it to every live view (the window's plots,
:mod:`app.ui.plots.live`), and draws the same snapshot into the scrolling plots
(half a tick later, so that the two plot panes never paint in one turn of the event loop)
and one RGB triad per sensor on a reference pose in the window's 3D view.
While a :class:`~app.io.mtx.recorder.Recorder` is attached the same tick
drains the buffer into the recording (:meth:`Recorder.poll`, which only hands
the samples to the recorder's writer thread: nothing is written on the GUI
thread).  New body places (the model's ``sensors``) move the triads.  The counters say
which numbers they show: in the preview everything since Connect (samples,
rate, dropped by the sample counter, corrupted frames), while recording those of
the take.  A port that vanishes is reported once through :attr:`LivePreview.lost`.

The live figure is a :class:`~app.ui.view3d.live_figure.LiveFigureLayer` of the
window's 3D view: the view hides the open file's body while it is shown (it would
stand in the way).  It is shown while the model's ``live_front`` is True: from
Connect on, and again from the next Record; a take just finished comes to the
front instead (the figure is removed, the take's body shown) while this panel's
own plots go on with the stream.  Nothing here touches the view's actors or
camera.
"""

from __future__ import annotations

import time

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import QLabel

from app.io.mtx.recorder import Recorder, RecorderStatus
from app.state.capture.model import CaptureState
from app.ui.capture.plots import LivePlots
from app.ui.view3d.live_figure import LiveFigureLayer

LIVE_LAYER = "live"  # the name of the live figure among the 3D view's layers
LIVE_PRIORITY = 10  # over an inertial file's sensor frames: the device is what is shown while connected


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

    def __init__(self, plots: LivePlots, counters: QLabel, model: CaptureState, view3d=None,
                 parent: QObject | None = None):
        super().__init__(parent)
        self.plots = plots
        self.counters = counters
        self.model = model
        self.view3d = view3d
        self.timer = QTimer(self)
        self.timer.setInterval(round(1000 / model.live_rate))
        self.timer.timeout.connect(self.tick)
        # this panel's plots draw the tick's snapshot half a period later (see tick)
        self.plots_timer = QTimer(self)
        self.plots_timer.setSingleShot(True)
        self.plots_timer.setInterval(round(500 / model.live_rate))
        self.plots_timer.timeout.connect(self._draw_plots)
        self._signals = None  # the snapshot's signals this panel's plots draw next
        self.session = None
        self.recorder: Recorder | None = None  # attached by the panel while recording
        self.figure: LiveFigureLayer | None = None
        self.names: list[str] = []
        self.last_status: RecorderStatus | None = None  # of the recording
        self.preview_status: RecorderStatus | None = None  # since Connect
        self._lost = False
        self._connected_at = 0.0
        self._meter = RateMeter()
        unsubscribe = model.subscribe(self._on_model)
        self.destroyed.connect(lambda *_: unsubscribe())

    def _on_model(self, event: str, value) -> None:
        if event == "sensors" and self.session is not None and tuple(value) != tuple(self.names):
            self.set_names(value)
        elif event == "live_rate":
            self.timer.setInterval(round(1000 / value))
            self.plots_timer.setInterval(round(500 / value))
        elif event == "live_front" and self.session is not None:
            self._show_figure(value)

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
        self._show_figure(self.model.live_front)

    def _show_figure(self, shown: bool) -> None:
        """The live figure in the 3D view while the stream is in front; a finished take is shown instead."""
        if shown and self.session is not None and self.view3d is not None:
            self.figure = self.view3d.add_layer(LIVE_LAYER, LiveFigureLayer(self.names, priority=LIVE_PRIORITY))
        elif not shown:
            self._remove_figure()

    def end(self) -> None:
        """Stop drawing and give the 3D view back to the open file."""
        self.timer.stop()
        self.plots_timer.stop()
        self._signals = None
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
        snapshot = self.model.sample_live()  # the one sampler: every live view draws this snapshot
        if snapshot is not None:
            # The window's plots drew the snapshot as it was published; these draw it half a period later, so
            # the two panes never repaint in one turn of the event loop (a pane whose scene changed repaints
            # the whole window's changes at once: both panes' paints were one 50-80 ms block, issue 21).
            self._signals = snapshot.signals
            if not self.plots_timer.isActive():  # a late tick must not put them off again: the newest is drawn
                self.plots_timer.start()
            if self.figure is not None:
                self.figure.show(snapshot.orientation)
                if self.figure.attached:  # under a covering layer (the reconstructed body) nothing to render
                    self.view3d.render()
        if status.ended and not self._lost:
            self._lost = True
            self.lost.emit(status.ended)

    def _draw_plots(self) -> None:
        if self._signals is not None and self.session is not None:
            self.plots.show(self._signals)

    def _preview_status(self) -> RecorderStatus:
        session = self.session
        stats = session.buffer.stats
        now = time.monotonic()
        return RecorderStatus(now - self._connected_at, stats.samples, self._meter.update(stats.samples, now),
                              stats.dropped, session.reader.parser.stats.checksum_errors, session.ended)

    def _remove_figure(self) -> None:
        if self.figure is not None:
            self.figure = None
            self.view3d.remove_layer(LIVE_LAYER)
