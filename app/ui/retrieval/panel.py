"""The retrieval panel: a library, a query, a ranked table; a selected hit plays beside the query.

* Library: open one, or build one from a folder (progress bar, cancel; files
  that could not be read are listed): :class:`~app.ui.retrieval.library.LibraryBox`.
* Query: the current file, the time range selected in the plots, the last
  live recording or the real units drawn over the file
  (:class:`~app.ui.retrieval.query_source.QuerySource`).  Its feature
  sequences are computed once; the feature-set selector only re-ranks (one
  search on the prepared library).
* The ranked table, filtered by class or actor; selecting a row aligns the
  hit with the query and plays both in the paired view.
* Or, with "Find: excerpts", the k best excerpts of the library's (long) takes
  (:class:`~app.ui.retrieval.excerpt_table.ExcerptTable`): a chosen excerpt plays
  against the query from its start, and "Open at excerpt" opens the take there.

What the panel finds lives in the window's
:class:`~app.state.retrieval.model.RetrievalState` (library, query, results,
selected hit), which the evaluation view and others read and subscribe to; a
pair asked for there (:meth:`~app.state.retrieval.model.RetrievalState.request_pair`)
is aligned here and shown in the paired view.

Three task runners (library, search, pair) so that a search never cancels a
library build; each drops stale results.
"""

from __future__ import annotations

from pathlib import Path

import pyqtgraph as pg
from PySide6.QtCore import Signal
from PySide6.QtWidgets import QComboBox, QFormLayout, QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from app.core.features import FEATURE_SETS
from app.state.retrieval import search as rs
from app.state.retrieval.model import Results, RetrievalState
from app.state.retrieval.pairs import prepare_pair
from app.ui.retrieval.excerpt_mode import ExcerptMode
from app.ui.retrieval.library import LibraryBox
from app.ui.retrieval.query_source import QuerySource, QueryUnavailable
from app.ui.retrieval.table import ALL, RankedTable
from app.ui.workers.tasks import TaskRunner


class RetrievalPanel(ExcerptMode, QWidget):
    """Library, query and ranked hits of one window."""

    libraryChanged = Signal()
    rankingChanged = Signal()
    hitPlayed = Signal()
    openAtRequested = Signal(str, float)  # a take to open as the shown file, at this time (s)

    def __init__(self, session, plots=None, paired=None, state: RetrievalState | None = None,
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.session, self.plots, self.paired = session, plots, paired
        self.state = state if state is not None else RetrievalState()
        self._unsubscribe = self.state.subscribe(self._on_state)
        self.library_box = LibraryBox()
        self.library_box.opened.connect(self._on_library_opened)
        self.library_box.failed.connect(self._error)
        # the library box's parts under the names the panel always had (tests, scripts, benchmarks)
        self.library_tasks, self.library_label = self.library_box.tasks, self.library_box.label
        self.progress, self.progress_text = self.library_box.progress, self.library_box.progress_text
        self.cancel_button, self.failures = self.library_box.cancel_button, self.library_box.failures
        self.search_tasks, self.pair_tasks = TaskRunner(self), TaskRunner(self)
        self._query_key = None
        self.ranking = None
        self.errors: list[str] = []
        self._build_widgets()

    def _build_widgets(self) -> None:
        self.query_source = QuerySource(self.session, self.plots, self)
        self.query_source.stale.connect(self._forget_query)
        # the source rows under the names the panel always had (tests, scripts)
        self.source_box, self.auto_box = self.query_source.source_box, self.query_source.auto_box
        self.level_box = self.query_source.level_box
        self.feature_box = QComboBox()
        self.feature_box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.feature_box.setMinimumContentsLength(10)  # long set names elide; the view keeps its width
        for fs in FEATURE_SETS:
            self.feature_box.addItem(rs.FEATURE_LABELS.get(fs, fs), fs)
        self.feature_box.setCurrentIndex(list(FEATURE_SETS).index("ghat") if "ghat" in FEATURE_SETS else 0)
        self.feature_box.currentIndexChanged.connect(lambda _i: self.search() if self.query else None)
        self.build_excerpt_widgets()
        self.search_button = QPushButton("Search")
        self.search_button.clicked.connect(self.search)
        self.class_box, self.actor_box = QComboBox(), QComboBox()
        self.class_box.setToolTip("Show only hits of this class")
        self.actor_box.setToolTip("Show only hits of this actor")
        for box in (self.class_box, self.actor_box):
            box.addItem(ALL)
            box.currentIndexChanged.connect(self._apply_filter)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        self.table = RankedTable()
        self.table.hitSelected.connect(self.play_hit)
        filters = QHBoxLayout()
        filters.addWidget(self.class_box, 1)
        filters.addWidget(self.actor_box, 1)
        form = QFormLayout()
        self.query_source.add_rows(form)
        form.addRow("Features:", self.feature_box)
        form.addRow("Find:", self.find_row)
        form.addRow("Filter:", filters)
        layout = QVBoxLayout(self)
        layout.addWidget(self.library_box)
        layout.addLayout(form)
        for widget in (self.search_button, self.status, self.table, self.excerpts):
            layout.addWidget(widget)
            layout.setStretchFactor(widget, int(widget in (self.table, self.excerpts)))

    # -- library (the LibraryBox does the work; these keep the panel's interface) ----------------
    @property
    def opened(self) -> rs.OpenLibrary | None:
        """The open library, prepared for search, or None."""
        return self.library_box.library

    @property
    def query(self) -> rs.Query | None:
        return self.state.query

    @property
    def last_recording(self) -> str | None:
        return self.state.last_recording

    def _on_state(self, event: str, value) -> None:
        if event == "pair_requested":
            self.play_pair(value.query, value.record, value.sequence, value.feature_set)
        elif event == "recording" and value and self.auto_box.isChecked():
            self.set_source("recording")
            if self.opened is not None:
                self.search()

    def choose_library(self) -> None:
        self.library_box.choose_library()

    def choose_build(self) -> None:
        self.library_box.choose_build()

    def open_library(self, folder) -> None:
        self.library_box.open_library(folder)

    def build_library(self, root, out) -> None:
        """Index ``root`` into ``out`` in the background (cancel keeps what was indexed)."""
        self.library_box.build_library(root, out)

    def cancel_build(self) -> None:
        self.library_box.cancel_build()

    def _on_library_opened(self, opened: rs.OpenLibrary) -> None:
        docs = opened.library.documents
        for box, values in ((self.class_box, {d.label for d in docs}), (self.actor_box, {d.actor for d in docs})):
            box.blockSignals(True)
            box.clear()
            box.addItems([ALL, *sorted(values)])
            box.blockSignals(False)
        self._query_key = None  # queries are at the library's rate
        self.show_excerpts([])
        self.state.set_library(opened)
        self.libraryChanged.emit()

    # -- query and ranking ----------------------------------------------------------------------
    @property
    def source(self) -> str:
        return self.query_source.source

    @property
    def region(self) -> pg.LinearRegionItem | None:
        """The query's time range item on the pitch plot (None until "range" is first chosen)."""
        return self.query_source.region

    @property
    def feature_set(self) -> str:
        return self.feature_box.currentData()

    def set_source(self, key: str) -> None:
        self.query_source.set_source(key)

    def set_range(self, start_s: float, stop_s: float) -> None:
        """Select the query's time range (seconds) as if dragged in the plots."""
        self.query_source.set_range(start_s, stop_s)

    def set_last_recording(self, folder: str) -> None:
        """A recording stopped: make it the query (and search, if asked and a library is open)."""
        self.state.set_last_recording(folder)

    def _forget_query(self) -> None:
        self._query_key = None

    def search(self) -> None:
        """Rank the library for the chosen query and feature set (off the GUI thread)."""
        if self.opened is None:
            return self._error("open or build a library first")
        collection = self.opened.collections.get(self.feature_set)
        if collection is None:
            return self._error(f"{self.opened.folder}: no document has the {self.feature_set} features")
        try:
            key, what, make = self.query_source.spec(self.opened.library.rate, self.last_recording)
        except QueryUnavailable as error:
            return self._error(str(error))
        query = self.query if key == self._query_key else None
        if self.mode == "excerpts":
            return self.search_excerpts(query, make, collection, key, what)
        self.status.setText(f"searching {len(collection)} documents …")
        self.search_tasks.start(rs.search_worker, query, make, collection,
                                on_done=lambda r, k=key: self._on_ranked(r, k), on_error=self._error, what=what)

    def _on_ranked(self, result, key) -> None:
        query, ranking = result
        self._query_key = key
        self.ranking = ranking
        collection = self.opened.collections[self.feature_set]
        self.state.set_query(query)
        self.state.set_results(Results(self.feature_set, ranking.indices, ranking.distances, collection))
        self.table.show_ranking(ranking.indices, ranking.distances, collection.records)
        self._apply_filter()
        best = collection.records[ranking.indices[0]] if len(ranking.indices) else None
        what = ("real units beside " if self.source == "measured" else "") + Path(self.query.name).name
        compared = self.query.describe()
        self.status.setText(f"{what}: {len(ranking.indices)} ranked by {rs.FEATURE_LABELS[self.feature_set]}"
                            + (f" ({compared})" if compared else "") + f"; best {best.name if best else '-'}; "
                            + rs.classes_among(collection.records, ranking.indices[:10]))
        self.rankingChanged.emit()

    def _apply_filter(self, *_args) -> None:
        self.table.apply_filter(self.class_box.currentText(), self.actor_box.currentText())

    # -- paired playback ------------------------------------------------------------------------
    def play_hit(self, document_index: int) -> None:
        """Align hit ``document_index`` (into the current feature collection) with the query and play both."""
        if self.query is None or self.paired is None:
            return
        collection = self.opened.collections[self.feature_set]
        record = collection.records[document_index]
        self.state.select_hit(document_index)
        self.play_pair(self.query, record, collection.sequences[document_index])

    def play_pair(self, query: rs.Query, record, sequence, feature_set: str | None = None) -> None:
        """Align ``record`` (feature ``sequence``) with ``query`` and play both in the paired view."""
        doc = self.session.document
        shown = doc if doc is not None and str(doc.path) == query.name else None
        self.status.setText(f"aligning with {record.name} …")
        self.pair_tasks.start(prepare_pair, query, shown, query.name, record, sequence,
                              feature_set or self.feature_set,
                              self.opened.library.rate, on_done=self._on_pair_ready, on_error=self._error,
                              what=record.path)

    def _on_pair_ready(self, pair) -> None:
        self.paired.show_pair(pair)
        self.status.setText(pair.match_label)
        self.hitPlayed.emit()

    def _error(self, message: str) -> None:
        self.errors.append(message)
        self.status.setText(message)

    def shutdown(self) -> None:
        self._unsubscribe()
        self.library_box.shutdown()
        for runner in (self.search_tasks, self.pair_tasks):
            runner.shutdown()

