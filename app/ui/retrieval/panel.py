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
excerpts, selected hit), which the evaluation view and others read and
subscribe to.  Pairs are played by the window's
:class:`~app.ui.retrieval.pair_player.PairPlayer`, which the evaluation view
calls too; the excerpt mode is a composed
:class:`~app.ui.retrieval.excerpt_mode.ExcerptSearch`.

Task runners of their own (library, search; the player's for pairs) so that a
search never cancels a library build; each drops stale results.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QComboBox, QFormLayout, QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from app.state.retrieval import search as rs
from app.state.retrieval.model import Results, RetrievalState
from app.state.retrieval.service import SearchOptions
from app.state.time_range import TimeRange
from app.ui.models import listen
from app.ui.retrieval.cluster_box import ClusterBox
from app.ui.retrieval.excerpt_mode import ExcerptSearch
from app.ui.retrieval.feature_box import feature_set_box
from app.ui.retrieval.library import LibraryBox
from app.ui.retrieval.pair_player import PairPlayer
from app.ui.retrieval.query_source import QuerySource, QueryUnavailable
from app.ui.retrieval.table import ALL, RankedTable
from app.ui.retrieval.warm_up import SearchWarmUp
from app.ui.workers.tasks import TaskRunner


class RetrievalPanel(QWidget):
    """Library, query and ranked hits of one window.

    Parameters
    ----------
    session
        The window's :class:`~app.ui.session.Session`.
    state : RetrievalState
        The window's retrieval state (a new one if not given).
    player : PairPlayer, optional
        Plays the pairs (the window's, shared with the evaluation view); without one no pair is played.
    query_range : TimeRange, optional
        The query's time range, shared with the plots panel that draws it.
    """

    libraryChanged = Signal()
    rankingChanged = Signal()
    hitPlayed = Signal()
    openAtRequested = Signal(str, float)  # a take to open as the shown file, at this time (s)

    def __init__(self, session, state: RetrievalState | None = None, player: PairPlayer | None = None,
                 query_range: TimeRange | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.state = state if state is not None else RetrievalState()
        self.player = player if player is not None else PairPlayer(session, None, self.state, self)
        self.player.aligning.connect(self._say)
        self.player.played.connect(self._on_pair_played)
        self.player.failed.connect(self._error)
        listen(self, self.state, self._on_state)
        self.library_box = LibraryBox()
        self.library_box.opened.connect(self._on_library_opened)
        self.library_box.failed.connect(self._error)
        self.search_tasks = TaskRunner(self)
        self.warm_up = SearchWarmUp(self)  # started by the launcher after the first paint
        self.warm_up.status.connect(self._say_while_idle)
        self._query_key = None
        self.ranking = None
        self.errors: list[str] = []
        self._build_widgets(query_range)

    def _build_widgets(self, query_range: TimeRange | None) -> None:
        self.query_source = QuerySource(self.session, query_range, self)
        self.query_source.stale.connect(self._forget_query)
        self.cluster_box = ClusterBox(self.search_tasks, self)  # where Search runs; its progress and Cancel
        self.cluster_box.status.connect(self._say)
        self.excerpt_search = ExcerptSearch(self.state, self.search_tasks, self.player, self, self.cluster_box.searcher)
        self.excerpt_search.modeChanged.connect(self._on_mode_changed)
        self.excerpt_search.status.connect(self._say)
        self.excerpt_search.found.connect(self._on_excerpts_found)
        self.excerpt_search.openAtRequested.connect(self.openAtRequested)
        self.feature_box = feature_set_box("ghat")
        self.feature_box.currentIndexChanged.connect(lambda _i: self.search() if self.query else None)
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
        form.addRow("Find:", self.excerpt_search.find_row)
        form.addRow("Filter:", filters)
        layout = QVBoxLayout(self)
        layout.addWidget(self.library_box)
        layout.addLayout(form)
        for widget in (self.search_button, self.cluster_box, self.status, self.table, self.excerpt_search.table):
            layout.addWidget(widget)
            layout.setStretchFactor(widget, int(widget in (self.table, self.excerpt_search.table)))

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
        if event == "recording" and value and self.query_source.auto_box.isChecked():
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
        self.state.set_library(opened)
        self.libraryChanged.emit()

    # -- query and ranking ----------------------------------------------------------------------
    @property
    def source(self) -> str:
        return self.query_source.source

    @property
    def mode(self) -> str:
        """What Search finds: ``"documents"`` or ``"excerpts"``."""
        return self.excerpt_search.mode

    def set_mode(self, key: str) -> None:
        self.excerpt_search.set_mode(key)

    def _on_mode_changed(self, mode: str) -> None:
        self.table.setVisible(mode == "documents")
        for box in (self.class_box, self.actor_box):
            box.setEnabled(mode == "documents")  # the filters hide rows of a ranking; k excerpts are few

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
            description = self.query_source.description(self.last_recording)
        except QueryUnavailable as error:
            return self._error(str(error))
        key = description.key
        query = self.query if key == self._query_key else None
        if self.mode == "excerpts":
            return self.excerpt_search.search(query, description, collection, self._error)
        self.status.setText(f"searching {len(collection)} documents …" + (
            " (the search kernels are still being compiled, first run only)" if self.warm_up.running else ""))
        rate, options = self.opened.library.rate, SearchOptions("documents")
        self.search_tasks.start(self.cluster_box.searcher(description, collection, options, rate, query), on_done=lambda found, k=key: self._on_ranked(found, k), on_error=self._error,
                                what=description.what)

    def _on_ranked(self, found, key) -> None:
        query, ranking = found.query, found.ranking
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

    def _on_excerpts_found(self, key) -> None:
        self._query_key = key
        self.rankingChanged.emit()

    def _apply_filter(self, *_args) -> None:
        self.table.apply_filter(self.class_box.currentText(), self.actor_box.currentText())

    # -- paired playback ------------------------------------------------------------------------
    def play_hit(self, document_index: int) -> None:
        """Align hit ``document_index`` (into the current feature collection) with the query and play both."""
        if self.query is None or not self.player.available:
            return
        collection = self.opened.collections[self.feature_set]
        self.state.select_hit(document_index)
        self.player.play(self.query, collection.records[document_index], collection.sequences[document_index],
                         self.feature_set)

    def _on_pair_played(self, pair) -> None:
        """A pair (asked for here or by another view) is shown in the paired view."""
        self.status.setText(pair.match_label)
        self.hitPlayed.emit()

    def _say(self, text: str) -> None:
        self.status.setText(text)

    def _say_while_idle(self, text: str) -> None:
        """The warm-up's step, unless the panel is saying something else (a search, a result)."""
        if not self.search_tasks.busy and (not self.status.text() or self.status.text().startswith("preparing")):
            self.status.setText(text)

    def _error(self, message: str) -> None:
        self.errors.append(message)
        self.status.setText(message)

    def shutdown(self) -> None:
        self.library_box.shutdown()
        self.search_tasks.shutdown()
        self.cluster_box.shutdown()  # after the searches that use its connection
        self.warm_up.shutdown()
        self.player.shutdown()

