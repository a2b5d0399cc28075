"""The window's plots follow a connected device's live stream during the preview.

While a device streams, the window's :class:`~app.state.capture.model.CaptureState`
publishes one snapshot of the stream per preview tick (``live``,
:mod:`app.state.capture.live_feed`); :class:`LiveFollower` draws each into the
plots through their :class:`LiveCurves` (the newest :data:`LIVE_WINDOW_S`
seconds of the chosen sensor, x relative to the newest sample) while the
capture state's ``live_front`` is True.  The open file's curves come back when a
take was just recorded (it comes to the front) or the device disconnects.  Nothing here samples the
stream or knows the capture panel: the plots only read the capture state.
"""

from __future__ import annotations

from typing import Callable

import pyqtgraph as pg
from PySide6.QtCore import QObject
from PySide6.QtWidgets import QGraphicsItem

from app.state.capture.live_feed import LIVE_WINDOW_S
from app.state.capture.model import CaptureState
from app.ui.plots.spec import PLOTS

#: While live the curves are drawn with 1-px (cosmetic) pens and without their pixmap caches: Qt's raster engine
#: strokes wider pens as polygons, and a curve whose data change every tick gains nothing from a cache it must
#: redraw, fill and blend each time (the pane's repaint 28 -> 12 ms of CPU; issue 21).  The file's look comes back
#: at :meth:`LiveCurves.end`.
LIVE_PEN_WIDTH = 1


class LiveCurves:
    """The plots' curves showing a live stream instead of the open file (a part of
    :class:`~app.ui.plots.panel.PlotsPanel`, which hands it what it draws into).

    Parameters
    ----------
    sensor_box : QComboBox
        The sensor chooser: while live it lists the connected sensors' body places.
    curves : dict
        ``(plot key, curve key)`` -> ``pg.PlotDataItem``; live values go to the "virtual" curves.
    cursors : list of ``pg.InfiniteLine``
        The frame cursors, hidden while live (there is no frame to show).
    x_plot : ``pg.PlotItem``
        The plot whose (linked) x range shows the live window, seconds before the newest sample.
    on_begin : callable
        The panel readies its plots for a stream (graphics shown, no gap shading, "measured" legends).
    on_end : callable
        The panel draws the open file again.
    """

    def __init__(self, sensor_box, curves: dict, cursors, x_plot, on_begin: Callable[[], None],
                 on_end: Callable[[], None]):
        self.sensor_box, self.curves, self.cursors, self.x_plot = sensor_box, curves, cursors, x_plot
        self.on_begin, self.on_end = on_begin, on_end
        self.active = False  # following a live stream instead of the open file
        self._file_look: dict = {}  # curve -> (pen, cache mode) of the open file's look, while live

    def begin(self, names) -> None:
        """Show the live stream of sensors ``names`` (body places) instead of the open file."""
        self.active = True
        self.sensor_box.blockSignals(True)
        self.sensor_box.clear()
        self.sensor_box.addItems([n.replace("_", " ") for n in names])
        self.sensor_box.blockSignals(False)
        self.on_begin()
        for cursor in self.cursors:
            cursor.setVisible(False)
        for curve in self.curves.values():
            curve.setData([], [])
            if curve not in self._file_look:
                pen = curve.opts["pen"]
                self._file_look[curve] = (pen, curve.curve.cacheMode())
                curve.setPen(pg.mkPen(pen.color(), width=LIVE_PEN_WIDTH, style=pen.style()))
                curve.curve.setCacheMode(QGraphicsItem.CacheMode.NoCache)
        self.x_plot.setXRange(-LIVE_WINDOW_S, 0.0, padding=0.01)

    def show(self, live) -> None:  # noqa: A003 - one call per published snapshot
        """Draw the chosen sensor of ``live`` (:class:`~app.state.capture.live_signals.LiveSignals`)."""
        k = self.sensor_box.currentIndex()
        if not self.active or not 0 <= k < live.acc.shape[1]:
            return
        for key, _title, _unit, curves in PLOTS:
            for field, column, *_rest in curves:
                values = getattr(live, field)[:, k]
                self.curves[(key, f"{field}{column}virtual")].setData(
                    live.times, values[:, column] if column is not None else values, connect="finite")

    def end(self) -> None:
        """Back to the open file."""
        if not self.active:
            return
        self.active = False
        for cursor in self.cursors:
            cursor.setVisible(True)
        for curve, (pen, cache) in self._file_look.items():
            curve.setPen(pen)
            curve.curve.setCacheMode(cache)
        self._file_look = {}
        self.on_end()


class LiveFollower(QObject):
    """Points ``curves`` (the plots' :class:`LiveCurves`) at the live stream while one runs.

    Parameters
    ----------
    curves : LiveCurves
    capture : CaptureState
        Its ``live_front``, ``sensors`` and ``live`` events drive the curves.
    parent : QObject
        The plots panel: the follower unsubscribes when it is destroyed.
    """

    def __init__(self, curves: LiveCurves, capture: CaptureState, parent: QObject):
        super().__init__(parent)
        self.curves, self.capture = curves, capture
        self.ticks = 0  # snapshots drawn
        self._unsubscribe = capture.subscribe(self._on_capture)
        parent.destroyed.connect(lambda *_: self._unsubscribe())

    def _on_capture(self, event: str, value) -> None:
        if event == "live_front":  # from Connect and each Record on; a finished take comes to the front
            if value:
                self.curves.begin(self.capture.sensors)
            else:
                self.curves.end()
        elif event == "sensors" and self.curves.active:
            self.curves.begin(value)
        elif event == "live" and self.curves.active:
            self.curves.show(value.signals)
            self.ticks += 1
