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
from app.ui.plots.panel import LIVE_WINDOW_S as WINDOW_S

LIVE_HZ = 30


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
