"""Per-sensor plots: θ̃ against θ, φ̃ against φ (the paper's Fig. 3, degrees) and
the local accelerations, on one shared and linked time axis.

A vertical cursor in every plot shows the session's frame; dragging any of them
sets the frame, so the 3D view follows.  Gap spans of the sensor are shaded.
The curves are named for what they are: "virtual" for the sensors simulated
from a mocap file, "measured" for a real recording (opened on its own, or as an
overlay drawn dashed over the virtual ones).  Legends sit in a row above each
plot, never on the data; all plots show seconds ("time (s)", no SI rescaling, so
a short file never switches one plot to ms).  Without a file the panel says
what to do instead of showing empty axes.
Curves are created once per document and only get new data when the sensor or
the overlay changes; during playback only the cursors move, and a move repaints
only the strips they leave and enter, from cached pixmaps of the curves and axes.
The plots, legends, curves and cursors are made once by
:func:`app.ui.plots.grid.build_grid`; this module shows the session in them.
The time ranges other panels need are models (:class:`app.state.time_range.TimeRange`):
the panel draws the query range on the pitch plot and writes drags back to it,
and keeps the view range at what the plots show (:mod:`app.ui.plots.ranges`).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QStackedWidget, QVBoxLayout, QWidget

from app.state.signals import SensorSignals
from app.state.time_range import TimeRange
from app.ui.plots.grid import build_grid
from app.ui.plots.live import LiveCurves
from app.ui.plots.ranges import RangeOverlay, ViewRangeWriter
from app.ui.plots.spec import PLOTS
from app.ui.session import Session

__all__ = ["PLOTS", "PlotsPanel"]

pg.setConfigOptions(antialias=False, background="w", foreground="#222")

GAP_BRUSH = pg.mkBrush(220, 60, 60, 45)
LEGEND_MARGIN_PX = 24  # the layout's and the legend's own margins around a row of entries
MAX_GAP_SPANS = 300  # beyond this the shading is noise; the longest spans are kept
EMPTY_TEXT = ("No file is open.\n\nOpen a C3D, ASF/AMC or Xsens file (File ▸ Open, or drop it on the window) "
              "to plot its sensors' pitch, roll and acceleration here.")


def _values(signals: SensorSignals, field: str, column: int | None) -> np.ndarray:
    values = getattr(signals, field)
    return values[:, column] if column is not None else values


class PlotsPanel(QWidget):
    """Signals of the session's current sensor, with a cursor synced both ways.

    Parameters
    ----------
    session : Session
    query_range : TimeRange, optional
        The retrieval query's time range, drawn on the pitch plot while shown (a new one if not given).
    view_range : TimeRange, optional
        Kept at the time range the plots show, seconds (a new one if not given).
    """

    def __init__(self, session: Session, query_range: TimeRange | None = None,
                 view_range: TimeRange | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.query_range = query_range if query_range is not None else TimeRange()
        self.view_range = view_range if view_range is not None else TimeRange()
        self.sensor_box = QComboBox()
        self.sensor_box.setToolTip("Sensor whose signals are plotted")
        self.sensor_box.currentIndexChanged.connect(self._on_box_changed)
        header = QHBoxLayout()
        self.sensor_label = QLabel("Sensor:")  # "Live sensor:" while the plots show a live stream
        header.addWidget(self.sensor_label)
        header.addWidget(self.sensor_box, 1)
        self.graphics = pg.GraphicsLayoutWidget()
        self.empty = QLabel(EMPTY_TEXT)
        self.empty.setWordWrap(True)
        self.empty.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.empty.setStyleSheet("color: #555; padding: 16px;")
        self.stack = QStackedWidget()
        self.stack.addWidget(self.empty)
        self.stack.addWidget(self.graphics)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(header)
        layout.addWidget(self.stack, 1)
        grid = build_grid(self.graphics)
        self.plots, self.legends, self.curves, self.cursors = grid.plots, grid.legends, grid.curves, grid.cursors
        for cursor in self.cursors:
            cursor.sigPositionChanged.connect(self._on_cursor_moved)
        self.query_overlay = RangeOverlay(self.plots["pitch"], self.query_range, parent=self)
        self.view_writer = ViewRangeWriter(self.plots["pitch"], self.view_range, parent=self)
        self._names = ("virtual", "measured")  # what the document's own curves and the overlay's are
        # a connected device's stream instead of the file (app.ui.plots.live)
        self.live_curves = LiveCurves(self.sensor_box, self.curves, self.cursors, self.plots["pitch"],
                                      on_begin=self._ready_for_live, on_end=self._on_session_motion)
        self._gaps: list[pg.LinearRegionItem] = []
        self._syncing = False
        self._overlay_in_legend = None  # None: the legends are not filled yet
        session.motionChanged.connect(self._on_session_motion)
        session.sensorChanged.connect(self._on_session_sensor)
        session.measuredChanged.connect(self._refresh_curves)
        session.frameChanged.connect(self._on_session_frame)

    @property
    def live(self) -> bool:
        """Following a live stream instead of the open file."""
        return self.live_curves.active

    def _ready_for_live(self) -> None:
        """The plots shown, no gap shading, the curves named "live", the time axis before now: a stream comes."""
        self.stack.setCurrentWidget(self.graphics)
        self._shade_gaps(None, 1.0)
        self._names, self._overlay_in_legend = ("live", "live"), None
        self._show_legends(False)
        self._label_time(live=True)

    def _label_time(self, live: bool) -> None:
        """The headers say what is shown: the live stream (seconds before now) or the open file."""
        self.sensor_label.setText("Live sensor:" if live else "Sensor:")
        self.plots[PLOTS[-1][0]].setLabel("bottom", "time before now (s)" if live else "time (s)")

    # -- session -> view ------------------------------------------------------------------------
    def _on_session_motion(self) -> None:
        if self.live:  # the live stream keeps the plots; the file is shown again at Disconnect
            return
        doc = self.session.document
        self._label_time(live=False)
        self.stack.setCurrentWidget(self.graphics if doc is not None else self.empty)
        # a real recording opened on its own is measured, not virtual
        self._names = ("measured" if doc is not None and doc.is_inertial else "virtual", "measured")
        self._overlay_in_legend = None  # the legends are rebuilt with the new names
        self.sensor_box.blockSignals(True)
        self.sensor_box.clear()
        if doc is not None:
            self.sensor_box.addItems([n.replace("_", " ") for n in doc.sensor_names])
        self.sensor_box.blockSignals(False)
        self._on_session_sensor(self.session.sensor)
        if doc is not None:
            self.plots["pitch"].setXRange(0, max(doc.n_frames - 1, 1) / doc.rate, padding=0.01)

    def _on_session_sensor(self, name: str) -> None:
        if self.live:
            return
        doc = self.session.document
        if doc is not None and name in doc.sensor_names:
            self.sensor_box.blockSignals(True)
            self.sensor_box.setCurrentIndex(doc.sensor_names.index(name))
            self.sensor_box.blockSignals(False)
        self._refresh_curves()

    def _refresh_curves(self) -> None:
        if self.live:
            return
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
        self._show_legends(measured is not None)
        self._shade_gaps(virtual, doc.rate if doc else 1.0)
        self._on_session_frame(self.session.frame)

    def _show_legends(self, overlay: bool) -> None:
        """Name the document's curves (virtual or measured), and the overlay's only while it is drawn."""
        if overlay == self._overlay_in_legend:
            return
        self._overlay_in_legend = overlay
        own, over = self._names
        for key, _title, _unit, curves in PLOTS:
            legend = self.legends[key]
            legend.clear()  # re-added in order: the document's curves first, then the overlay's
            for source in ("virtual", "measured") if overlay else ("virtual",):
                for field, column, *_rest in curves:
                    curve = self.curves[(key, f"{field}{column}{source}")]
                    legend.addItem(curve, f"{curve.opts['name']} {own if source == 'virtual' else over}")
        self._fit_legends()

    def _fit_legends(self) -> None:
        """All of a legend's entries in one row where they fit the panel's width, else two rows."""
        room = self.graphics.width() - LEGEND_MARGIN_PX
        for legend in self.legends.values():
            entries = len(legend.items)
            one_row = sum(sample.boundingRect().width() + label.item.boundingRect().width() + 2 * legend.layout
                          .horizontalSpacing() for sample, label in legend.items)
            legend.setColumnCount(max(entries, 1) if one_row <= room else max((entries + 1) // 2, 1))

    def resizeEvent(self, event) -> None:  # noqa: N802 - Qt override
        super().resizeEvent(event)
        self._fit_legends()  # only the column count: plot widths do not depend on it (no resize loop)

    def legend_names(self, key: str) -> list[str]:
        """The entries of plot ``key``'s legend, in order."""
        return [label.text for _sample, label in self.legends[key].items]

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
        if self.live:
            return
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
        if self.live:
            return  # the next live tick draws the chosen sensor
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

    def show_opening(self, names: list[str]) -> None:
        """While files are being opened the empty plots say so, not "No file is open" (``[]``: back to that)."""
        self.empty.setText(f"Opening {', '.join(names)} …" if names else EMPTY_TEXT)
