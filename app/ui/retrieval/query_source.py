"""Where the retrieval panel's query comes from: the shown file, a time range of it, a recording or real units.

:class:`QuerySource` owns the "Query:" rows of the retrieval panel (the source
selector, "search when a recording stops", "level real units…", the body places
compared) and shows or hides the query's time range, a model
(:class:`~app.state.time_range.TimeRange`) that the plots panel draws and the
user drags.  It describes the chosen source as plain data
(:meth:`QuerySource.description`, a
:class:`~app.state.retrieval.query.QueryDescription`) that the search service
builds the query from off the GUI thread, as ``xmodal query`` does; and it says when a cached
query no longer matches what the source would give (``stale``): another motion
shown for "current"/"range", levelling switched for "measured".  The panel
(:mod:`app.ui.retrieval.panel`) keeps the cache and runs the search.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QCheckBox, QComboBox, QFormLayout, QGridLayout, QWidget

from app.core.placements import PAPER_SENSORS
from app.state.retrieval.query import QueryDescription
from app.state.time_range import TimeRange

SHORT_PLACES = {"hip": "hip", "left_lower_leg": "L shank", "right_lower_leg": "R shank",
                "left_lower_arm": "L forearm", "right_lower_arm": "R forearm"}  # the check boxes' labels
SOURCES = {"current": "the current file", "range": "time range selected in the plots",
           "recording": "the last live recording", "measured": "the real units drawn over the file"}


class QueryUnavailable(Exception):
    """The chosen source cannot give a query now; the message says what to do (shown in the status line)."""


class QuerySource(QObject):
    """The query's source rows of one retrieval panel.

    Parameters
    ----------
    session
        The window's :class:`~app.ui.session.Session` (its document, overlay and rate).
    query_range : TimeRange, optional
        The query's time range (seconds), shared with the plots panel that draws it; a new one if not given.
    parent
        The owning Qt object (the panel).
    """

    stale = Signal()  # a query made earlier from this source would differ now

    def __init__(self, session, query_range: TimeRange | None = None, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self.query_range = query_range if query_range is not None else TimeRange()
        self.source_box = QComboBox()
        for key, text in SOURCES.items():
            self.source_box.addItem(text, key)
        self.source_box.currentIndexChanged.connect(self._on_source_changed)
        self.auto_box = QCheckBox("search when a recording stops")
        self.auto_box.setChecked(True)
        self.level_box = QCheckBox("level real units by their mean gravity")
        self.level_box.setToolTip("Turn each real unit into the library's sensor frame from its mean gravity "
                                  "direction (units strapped on in any orientation); the turn about the "
                                  "vertical stays unknown")
        self.level_box.setChecked(True)
        self.level_box.setVisible(False)  # only for the real-units source
        self.level_box.toggled.connect(lambda _on: self.stale.emit())
        self.sensor_boxes = {}  # body place -> its check box; all checked: every place the recording has
        self.sensor_row = QWidget()
        grid = QGridLayout(self.sensor_row)  # three a row: the dock stays narrow
        grid.setContentsMargins(0, 0, 0, 0)
        for number, place in enumerate(PAPER_SENSORS):
            box = QCheckBox(SHORT_PLACES.get(place, place))
            box.setToolTip(f"compare {place} (unchecked: left out on both sides, as xmodal query --sensors)")
            box.setChecked(True)
            box.toggled.connect(lambda _on: self.stale.emit())
            grid.addWidget(box, number // 3, number % 3)
            self.sensor_boxes[place] = box
        session.motionChanged.connect(self._on_session_motion)

    def add_rows(self, form: QFormLayout) -> None:
        """Put the source rows into the panel's form (one form: the labels line up with the panel's own rows)."""
        form.addRow("Query:", self.source_box)
        form.addRow("", self.auto_box)
        form.addRow("", self.level_box)
        form.addRow("Sensors:", self.sensor_row)

    @property
    def source(self) -> str:
        """The chosen source: a key of :data:`SOURCES`."""
        return self.source_box.currentData()

    @property
    def sensors(self) -> tuple | None:
        """The body places chosen, or None when all five are (every one the recording has is compared)."""
        chosen = tuple(place for place, box in self.sensor_boxes.items() if box.isChecked())
        return None if len(chosen) == len(PAPER_SENSORS) else chosen

    def set_sensors(self, places) -> None:
        """Compare only ``places`` (None: all five)."""
        for place, box in self.sensor_boxes.items():
            box.setChecked(places is None or place in places)

    def set_source(self, key: str) -> None:
        self.source_box.setCurrentIndex(list(SOURCES).index(key))

    def set_range(self, start_s: float, stop_s: float) -> None:
        """Select the query's time range (seconds) as if dragged in the plots."""
        self.set_source("range")
        self.query_range.set_span(start_s, stop_s)

    def _on_source_changed(self, _index: int) -> None:
        if self.source == "range" and self.query_range.span is None:
            doc = self.session.document
            end = doc.n_frames / doc.rate if doc else 1.0
            self.query_range.set_span(0.25 * end, 0.5 * end)
        self.query_range.set_shown(self.source == "range")
        self.level_box.setVisible(self.source == "measured")

    def _on_session_motion(self) -> None:
        if self.source in ("current", "range"):
            self.stale.emit()

    def _range_frames(self) -> tuple[int, int] | None:
        """The selected range as frames ``(start, stop)`` of the shown motion (stop exclusive), or None."""
        return self.query_range.frames(self.session.rate)

    def description(self, last_recording: str | None) -> QueryDescription:
        """The chosen source as the search service takes it (:func:`app.state.retrieval.service.search`).

        Its :attr:`~app.state.retrieval.query.QueryDescription.key` names the query: equal keys
        build equal queries (the panel's cache key).

        Raises
        ------
        QueryUnavailable
            Nothing to make the query from (no file, recording or real units yet).
        """
        doc = self.session.document
        if self.source == "recording":
            if not last_recording:
                raise QueryUnavailable("no live recording yet: record one in the capture panel")
            return QueryDescription("file", str(last_recording), sensors=self.sensors)
        if self.source == "measured":
            overlay = self.session.overlay
            if doc is None or overlay is None:
                raise QueryUnavailable("open an Xsens recording beside the take first (File ▸ Open Xsens folder "
                                       "beside…); its real units are the query")
            return QueryDescription("units", str(doc.path), sensors=self.sensors, level=self.level_box.isChecked(),
                                    origin=str(overlay.recording.provenance.source), data=overlay.recording)
        if doc is None:
            raise QueryUnavailable("open a file first; it is the query")
        frames = self._range_frames() if self.source == "range" else None
        return QueryDescription("document", str(doc.path), frames=frames, sensors=self.sensors, data=doc)
