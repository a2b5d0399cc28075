"""The window's plots follow a connected device's live stream during the preview.

While the window's :class:`~app.state.capture.model.CaptureState` is streaming, a
30 Hz timer draws the newest :data:`WINDOW_S` seconds of the chosen sensor
(:meth:`CaptureState.live_window`) into the plots' curves, x relative to the
newest sample; the open file's curves come back when the device disconnects.
The plots only read the capture state: nothing here knows the capture panel.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, QTimer

from app.state.capture.model import CaptureState
from app.ui.plots.spec import PLOTS

LIVE_HZ = 30
LIVE_WINDOW_S = 10.0  # seconds of the live stream shown
WINDOW_S = LIVE_WINDOW_S


class LiveFollower(QObject):
    """Points ``plots`` (a :class:`~app.ui.plots.panel.PlotsPanel`) at the live stream while one runs."""

    def __init__(self, plots, capture: CaptureState, parent: QObject | None = None):
        super().__init__(parent or plots)
        self.plots, self.capture = plots, capture
        self.timer = QTimer(self)
        self.timer.setInterval(round(1000 / LIVE_HZ))
        self.timer.timeout.connect(self.tick)
        self.ticks = 0
        self._unsubscribe = capture.subscribe(self._on_capture)
        plots.destroyed.connect(lambda *_: self._unsubscribe())

    def _on_capture(self, event: str, value) -> None:
        if event == "connection":
            if value is not None:
                self.plots.begin_live(self.capture.sensors)
                self.timer.start()
            else:
                self.timer.stop()
                self.plots.end_live()
        elif event == "sensors" and self.timer.isActive():
            self.plots.begin_live(value)

    def tick(self) -> None:
        live = self.capture.live_window(WINDOW_S)
        if live is not None:
            self.plots.show_live(live)
            self.ticks += 1


class LiveCurves:
    """The part of :class:`~app.ui.plots.panel.PlotsPanel` that draws a live stream instead of the open file.

    Expects the panel's ``sensor_box``, ``stack``, ``graphics``, ``cursors``, ``curves``, ``plots`` and its
    legend and gap helpers.
    """

    def begin_live(self, names) -> None:
        """Show the live stream of sensors ``names`` (body places) instead of the open file."""
        self.live = True
        self.sensor_box.blockSignals(True)
        self.sensor_box.clear()
        self.sensor_box.addItems([n.replace("_", " ") for n in names])
        self.sensor_box.blockSignals(False)
        self.stack.setCurrentWidget(self.graphics)
        self._shade_gaps(None, 1.0)
        for cursor in self.cursors:
            cursor.setVisible(False)
        for curve in self.curves.values():
            curve.setData([], [])
        self._names, self._overlay_in_legend = ("measured", "measured"), None
        self._show_legends(False)
        self.plots["pitch"].setXRange(-LIVE_WINDOW_S, 0.0, padding=0.01)

    def show_live(self, live) -> None:
        """Draw the chosen sensor of ``live`` (:class:`~app.state.capture.live_signals.LiveSignals`)."""
        k = self.sensor_box.currentIndex()
        if not self.live or not 0 <= k < live.acc.shape[1]:
            return
        for key, _title, _unit, curves in PLOTS:
            for field, column, *_rest in curves:
                values = getattr(live, field)[:, k]
                self.curves[(key, f"{field}{column}virtual")].setData(
                    live.times, values[:, column] if column is not None else values, connect="finite")

    def end_live(self) -> None:
        """Back to the open file."""
        if not self.live:
            return
        self.live = False
        for cursor in self.cursors:
            cursor.setVisible(True)
        self._on_session_motion()
