"""Per-sensor plots: θ̃ against θ, φ̃ against φ (the paper's Fig. 3, degrees) and
the local accelerations, on one shared and linked time axis.

A vertical cursor in every plot shows the session's frame; dragging any of them
sets the frame, so the 3D view follows.  Gap spans of the sensor are shaded.
With an Xsens overlay its measured signals are drawn dashed over the virtual ones
(and listed in the legends, which otherwise name only the virtual curves).
Curves are created once per document and only get new data when the sensor or
the overlay changes; during playback only the cursors move.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QGraphicsItem, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from app.ui.session import Session
from app.state.signals import SensorSignals

pg.setConfigOptions(antialias=False, background="w", foreground="#222")

# plot key, title, y label, curves: (signal field, column or None, legend name, colour, Xsens colour)
PLOTS = (
    ("pitch", "pitch", "°", (("theta_tilde", None, "θ̃", "#4f8fe8", "#0b2a66"),
                                   ("theta", None, "θ", "#f5a623", "#8a3b00"))),
    ("roll", "roll", "°", (("phi_tilde", None, "φ̃", "#4f8fe8", "#0b2a66"),
                                 ("phi", None, "φ", "#f5a623", "#8a3b00"))),
    ("acc", "local acceleration", "m/s²", (("acc", 0, "a_x", "#e36a6a", "#7a0000"),
                                           ("acc", 1, "a_y", "#5cc15c", "#0b5a0b"),
                                           ("acc", 2, "a_z", "#6a7ff0", "#0a1a80"))),
)
GAP_BRUSH = pg.mkBrush(220, 60, 60, 45)
AXIS_WIDTH_PX = 62
MAX_GAP_SPANS = 300  # beyond this the shading is noise; the longest spans are kept


def _values(signals: SensorSignals, field: str, column: int | None) -> np.ndarray:
    values = getattr(signals, field)
    return values[:, column] if column is not None else values


class PlotsPanel(QWidget):
    """Signals of the session's current sensor, with a cursor synced both ways."""

    def __init__(self, session: Session, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.sensor_box = QComboBox()
        self.sensor_box.setToolTip("Sensor whose signals are plotted")
        self.sensor_box.currentIndexChanged.connect(self._on_box_changed)
        header = QHBoxLayout()
        header.addWidget(QLabel("Sensor:"))
        header.addWidget(self.sensor_box, 1)
        self.graphics = pg.GraphicsLayoutWidget()
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(header)
        layout.addWidget(self.graphics, 1)
        self.plots: dict[str, pg.PlotItem] = {}
        self.cursors: list[pg.InfiniteLine] = []
        self.curves: dict[tuple[str, str], pg.PlotDataItem] = {}
        self._gaps: list[pg.LinearRegionItem] = []
        self._syncing = False
        self._xsens_in_legend = False
        self._build_plots()
        session.motionChanged.connect(self._on_session_motion)
        session.sensorChanged.connect(self._on_session_sensor)
        session.measuredChanged.connect(self._refresh_curves)
        session.frameChanged.connect(self._on_session_frame)

    def _build_plots(self) -> None:
        first = None
        for row, (key, title, unit, curves) in enumerate(PLOTS):
            # No plot title: titles are LabelItems inside the layout, and twice a test run stalled in a
            # LabelItem resize loop; the axis label carries the name instead.
            plot = self.graphics.addPlot(row=row, col=0)
            plot.setLabel("left", f"{title} ({unit})")
            # A fixed axis width: with X-linked views, tick labels of changing width resized the views,
            # which re-ranged the linked ones, and so on; that repaint loop held the GIL and starved the
            # loader threads (seen as a stalled load in the tests).  It also aligns the three plots.
            plot.getAxis("left").setWidth(AXIS_WIDTH_PX)
            plot.showGrid(x=True, y=True, alpha=0.25)
            plot.setDownsampling(auto=True, mode="peak")
            plot.setClipToView(True)
            plot.addLegend(offset=(-4, 4), labelTextSize="8pt", colCount=len(curves), verSpacing=-6,
                           brush=pg.mkBrush(255, 255, 255, 210))
            if first is None:
                first = plot
            else:
                plot.setXLink(first)
            if row == len(PLOTS) - 1:
                plot.setLabel("bottom", "time", units="s")
            for field, column, name, colour, dark in curves:
                for source, label, colour_of, style in (("virtual", "virtual", colour, Qt.PenStyle.SolidLine),
                                                        ("measured", "Xsens", dark, Qt.PenStyle.DashLine)):
                    pen = pg.mkPen(colour_of, width=1.6 if source == "virtual" else 1.3, style=style)
                    # the Xsens entries join the legend only while an overlay is shown (_show_xsens_legend)
                    curve = plot.plot([], [], pen=pen, name=f"{name} {label}" if source == "virtual" else None)
                    curve.opts["name"] = f"{name} {label}"
                    # Cached as a pixmap: a moving cursor then repaints from the cache, not the whole path.
                    curve.curve.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
                    self.curves[(key, f"{field}{column}{source}")] = curve
            cursor = pg.InfiniteLine(pos=0.0, angle=90, movable=True, pen=pg.mkPen("#444", width=1.5),
                                     hoverPen=pg.mkPen("#ff8c00", width=3))
            cursor.setZValue(20)
            cursor.sigPositionChanged.connect(self._on_cursor_moved)
            plot.addItem(cursor, ignoreBounds=True)
            self.cursors.append(cursor)
            self.plots[key] = plot

    # -- session -> view ------------------------------------------------------------------------
    def _on_session_motion(self) -> None:
        doc = self.session.document
        self.sensor_box.blockSignals(True)
        self.sensor_box.clear()
        if doc is not None:
            self.sensor_box.addItems([n.replace("_", " ") for n in doc.sensor_names])
        self.sensor_box.blockSignals(False)
        self._on_session_sensor(self.session.sensor)
        if doc is not None:
            self.plots["pitch"].setXRange(0, max(doc.n_frames - 1, 1) / doc.rate, padding=0.01)

    def _on_session_sensor(self, name: str) -> None:
        doc = self.session.document
        if doc is not None and name in doc.sensor_names:
            self.sensor_box.blockSignals(True)
            self.sensor_box.setCurrentIndex(doc.sensor_names.index(name))
            self.sensor_box.blockSignals(False)
        self._refresh_curves()

    def _refresh_curves(self) -> None:
        doc, overlay, name = self.session.document, self.session.overlay, self.session.sensor
        virtual = doc.signals.get(name) if doc else None
        measured = overlay.signals.get(name) if overlay else None
        times = np.arange(doc.n_frames) / doc.rate if doc else np.zeros(0)
        for key, _title, _unit, curves in PLOTS:
            for field, column, _name, _colour, _dark in curves:
                for source, signals in (("virtual", virtual), ("measured", measured)):
                    curve = self.curves[(key, f"{field}{column}{source}")]
                    if signals is None:
                        curve.setData([], [])
                    else:
                        curve.setData(times, _values(signals, field, column), connect="finite")
        self._show_xsens_legend(measured is not None)
        self._shade_gaps(virtual, doc.rate if doc else 1.0)
        self._on_session_frame(self.session.frame)

    def _show_xsens_legend(self, show: bool) -> None:
        """List the dashed Xsens curves in the legends only while there is an overlay to draw them."""
        if show == self._xsens_in_legend:
            return
        self._xsens_in_legend = show
        for key, _title, _unit, curves in PLOTS:
            legend = self.plots[key].legend
            legend.clear()  # re-added in order: the virtual curves first, then (below them) the Xsens ones
            for source in ("virtual", "measured") if show else ("virtual",):
                for field, column, *_rest in curves:
                    curve = self.curves[(key, f"{field}{column}{source}")]
                    legend.addItem(curve, curve.opts["name"])

    def legend_names(self, key: str) -> list[str]:
        """The entries of plot ``key``'s legend, in order."""
        return [label.text for _sample, label in self.plots[key].legend.items]

    def _shade_gaps(self, signals: SensorSignals | None, rate: float) -> None:
        for region in self._gaps:
            region.getViewBox().removeItem(region) if region.getViewBox() else None
        self._gaps = []
        if signals is None:
            return
        runs = sorted(signals.gap_runs(), key=lambda r: r[0] - r[1])[:MAX_GAP_SPANS]
        for start, stop in runs:
            for plot in self.plots.values():
                region = pg.LinearRegionItem(values=((start - 0.5) / rate, (stop - 0.5) / rate), movable=False,
                                             brush=GAP_BRUSH, pen=pg.mkPen(None))
                region.setZValue(-10)
                plot.addItem(region, ignoreBounds=True)
                self._gaps.append(region)

    def _on_session_frame(self, frame: int) -> None:
        t = frame / self.session.rate
        self._syncing = True
        try:
            for cursor in self.cursors:
                cursor.setValue(t)
        finally:
            self._syncing = False

    # -- view -> session ------------------------------------------------------------------------
    def _on_cursor_moved(self, cursor: pg.InfiniteLine) -> None:
        if not self._syncing:
            self.session.set_time(cursor.value())

    def _on_box_changed(self, index: int) -> None:
        doc = self.session.document
        if doc is not None and 0 <= index < len(doc.sensor_names):
            self.session.set_sensor(doc.sensor_names[index])

    # -- export ---------------------------------------------------------------------------------
    @property
    def gap_spans(self) -> int:
        return len(self._gaps) // len(self.plots)

    def visible_table(self) -> tuple[list[str], np.ndarray]:
        """Column names and (T', C) values of the plotted curves inside the visible time range."""
        doc = self.session.document
        if doc is None:
            return ["time_s"], np.zeros((0, 1))
        lo, hi = self.plots["pitch"].viewRange()[0]
        frames = np.arange(doc.n_frames)
        times = frames / doc.rate
        keep = (times >= lo) & (times <= hi)
        names, columns = ["time_s"], [times[keep]]
        for key, curve in self.curves.items():
            x, y = curve.getOriginalDataset()
            if x is None or len(x) == 0:
                continue
            names.append(f"{key[0]}_{key[1].replace('None', '')}")
            columns.append(np.asarray(y)[keep])
        return names, np.column_stack(columns)
