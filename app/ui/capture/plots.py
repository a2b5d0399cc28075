"""Scrolling live plots of the capture panel: acceleration, θ̃ and θ of one sensor.

The panel's timer (30 Hz, independent of the device rate, while connected:
in the preview and while recording) calls
:meth:`LivePlots.show` with the signals of the tick's one published snapshot; curves are made once
and only get new data (the PlotJuggler pattern: no signal per sample).  Each plot's legend is a row
above it, never over the curves.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from app.state.capture.live_feed import LIVE_WINDOW_S
from app.state.capture.live_signals import LiveSignals

WINDOW_S = LIVE_WINDOW_S  # seconds of history on screen: the whole published snapshot
ACC_COLOURS = ("#e36a6a", "#5cc15c", "#6a7ff0")
#: 1-px (cosmetic) lines: Qt's raster engine strokes wider pens as polygons, which made each repaint of these
#: scrolling curves ~2.5x dearer (15.8 against 6.4 ms of CPU for the pane; issue 21, docs/reconstruction_output.md).
PEN_WIDTH = 1
AXIS_WIDTH_PX = 48


class LivePlots(QWidget):
    """Acceleration and pitch (θ̃ from the acceleration, θ from the orientation) of the chosen sensor."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.sensor_box = QComboBox()
        self.sensor_box.setToolTip("Sensor whose live signals are plotted")
        header = QHBoxLayout()
        header.addWidget(QLabel("Live sensor:"))
        header.addWidget(self.sensor_box, 1)
        self.graphics = pg.GraphicsLayoutWidget()
        self.graphics.setMinimumHeight(200)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(header)
        layout.addWidget(self.graphics, 1)
        # Each legend is a row of its own above its plot, never inside it: in the panel's narrow plots a
        # legend in the view box covered the newest second of the curves (issue 24, point 4).  No plot
        # titles (LabelItems in the layout once stalled a test run in a resize loop): the legend and the
        # axis label say what is drawn.
        self.graphics.ci.setContentsMargins(2, 2, 2, 2)  # the panel is narrow and short: room for the curves
        self.graphics.ci.layout.setVerticalSpacing(0)
        self.acc_legend = self._legend(row=0)
        self.acc_plot = self.graphics.addPlot(row=1, col=0)
        self.acc_plot.setLabel("left", "acc. (m/s²)")
        self.pitch_legend = self._legend(row=2)
        self.pitch_plot = self.graphics.addPlot(row=3, col=0)
        self.pitch_plot.setLabel("left", "pitch (°)")
        self.acc_plot.getAxis("bottom").setStyle(showValues=False)  # the same seconds as the plot below
        self.pitch_plot.setLabel("bottom", "time before now (s)")
        for plot in (self.acc_plot, self.pitch_plot):
            plot.showGrid(x=True, y=True, alpha=0.25)
            plot.getAxis("left").setWidth(AXIS_WIDTH_PX)  # aligned plots; no width change as ticks change
            for side in ("left", "bottom"):
                plot.getAxis(side).enableAutoSIPrefix(False)
        self.acc_curves = [self.acc_plot.plot([], [], pen=pg.mkPen(c, width=PEN_WIDTH), name=f"a_{axis}")
                           for c, axis in zip(ACC_COLOURS, "xyz")]
        self.pitch_plot.setYRange(0, 180)
        # the range is set on one plot only: pyqtgraph links x by screen pixels, and a range set on the
        # second before the layout had aligned them came back to the first as -9.7 .. 0 s
        self.acc_plot.setXRange(-WINDOW_S, 0.0, padding=0.0)
        self.pitch_plot.setXLink(self.acc_plot)
        self.tilde_curve = self.pitch_plot.plot([], [], pen=pg.mkPen("#4f8fe8", width=PEN_WIDTH), name="θ̃ (acc.)")
        self.theta_curve = self.pitch_plot.plot([], [], pen=pg.mkPen("#f5a623", width=PEN_WIDTH), name="θ (orient.)")
        for curve in self.acc_curves:
            self.acc_legend.addItem(curve, curve.opts["name"])
        for curve in (self.tilde_curve, self.theta_curve):
            self.pitch_legend.addItem(curve, curve.opts["name"])
        self.updates = 0

    def _legend(self, row: int) -> pg.LegendItem:
        legend = pg.LegendItem(colCount=3, labelTextSize="8pt", verSpacing=-6, horSpacing=8)
        legend.layout.setContentsMargins(2, 0, 2, 0)  # a thin row: the plots keep the height
        self.graphics.addItem(legend, row=row, col=0)
        return legend

    @property
    def legends(self) -> dict[pg.LegendItem, pg.PlotItem]:
        """Each legend and the plot it names (tests check that no legend covers a curve)."""
        return {self.acc_legend: self.acc_plot, self.pitch_legend: self.pitch_plot}

    def set_sensors(self, names) -> None:
        """Name the sensors (bus order); the chosen one stays chosen when only the names change."""
        index = self.sensor_box.currentIndex()
        self.sensor_box.clear()
        self.sensor_box.addItems([n.replace("_", " ") for n in names])
        if 0 <= index < self.sensor_box.count():
            self.sensor_box.setCurrentIndex(index)

    @property
    def sensor_index(self) -> int:
        return max(self.sensor_box.currentIndex(), 0)

    def show(self, live: LiveSignals) -> None:  # noqa: A003 - the panel's one call per tick
        """Draw the window ``live`` (times relative to the newest sample)."""
        k = min(self.sensor_index, live.acc.shape[1] - 1) if live.acc.ndim == 3 and live.acc.shape[1] else 0
        keep = live.times >= -WINDOW_S
        t = live.times[keep]
        if live.acc.ndim == 3 and live.acc.shape[1]:
            for axis, curve in enumerate(self.acc_curves):
                curve.setData(t, live.acc[keep, k, axis], connect="finite")
            self.tilde_curve.setData(t, live.theta_tilde[keep, k], connect="finite")
            self.theta_curve.setData(t, live.theta[keep, k], connect="finite")
        self.updates += 1

    def clear(self) -> None:
        for curve in (*self.acc_curves, self.tilde_curve, self.theta_curve):
            curve.setData([], [])

    def curve_points(self) -> int:
        """Points in the acceleration x curve (tests check that data arrived)."""
        x, _ = self.acc_curves[0].getData()
        return 0 if x is None else int(np.size(x))
