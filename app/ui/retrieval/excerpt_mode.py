"""The retrieval panel's "Find: excerpts" mode: the k best excerpts of long takes, played and opened.

:class:`ExcerptSearch` is composed into :class:`~app.ui.retrieval.panel.RetrievalPanel`
and gets everything it works with in its constructor: the window's
:class:`~app.state.retrieval.model.RetrievalState` (the query and the excerpts
found live there), the task runner the search runs in (the panel's search
runner, so a newer search of either mode drops an older one's result) and the
:class:`~app.ui.retrieval.pair_player.PairPlayer` that plays a chosen excerpt.
The search runs :func:`app.state.retrieval.service.search` off the GUI
thread; a chosen excerpt is aligned by
:func:`~app.state.retrieval.excerpts.prepare_excerpt_pair` and played from its
start.  What it tells its panel are its own signals (``modeChanged``,
``status``, ``found``, ``openAtRequested``); it never reads the panel.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QComboBox, QHBoxLayout

from app.core.dtw.excerpt.rule import ExcerptRule
from app.state.retrieval import excerpts as rx
from app.state.retrieval import search as rs
from app.state.retrieval.model import Excerpts, RetrievalState
from app.state.retrieval.service import SearchOptions, search
from app.ui.models import listen
from app.ui.retrieval.excerpt_table import ExcerptTable

MODES = {"documents": "whole documents", "excerpts": f"the {rx.EXCERPTS_K} best excerpts of long takes"}
#: The excerpt rules offered (docs/retrieval.md compares them), the default first.
RULES = [ExcerptRule(), ExcerptRule(2, "per-frame"), ExcerptRule(3, "normalized"), ExcerptRule(3, "accumulated"),
         ExcerptRule(2, "accumulated")]


class ExcerptSearch(QObject):
    """The mode and rule selectors (``mode_box``, ``rule_box``; both in ``find_row``), the excerpt table
    (``table``) and the search behind them.

    Parameters
    ----------
    retrieval : RetrievalState
        Gets the query and the excerpts found; its ``excerpts`` event fills the table.
    tasks : TaskRunner
        Runs the search (off the GUI thread).
    player : PairPlayer
        Plays a chosen excerpt.
    searcher : callable, optional
        ``searcher(description, collection, options, rate, query)`` -> the task that searches (the panel's
        :meth:`~app.ui.retrieval.cluster_box.ClusterBox.searcher`: on the cluster chosen); default: here.
    """

    modeChanged = Signal(str)  # "documents" or "excerpts"
    status = Signal(str)  # a line for the panel's status
    found = Signal(object)  # the cache key of the query the excerpts were found for
    openAtRequested = Signal(str, float)  # a take to open as the shown file, at this time (s)

    def __init__(self, retrieval: RetrievalState, tasks, player, parent: QObject | None = None, searcher=None):
        super().__init__(parent)
        self.retrieval, self.tasks, self.player = retrieval, tasks, player
        self.searcher = searcher or (lambda d, c, o, r, q: lambda _task: search(d, c, o, r, q))
        self.mode_box = QComboBox()
        self.mode_box.setToolTip("Rank whole documents, or find where in the library's (long) takes the "
                                 "query happens (subsequence DTW: free start and end)")
        for key, text in MODES.items():
            self.mode_box.addItem(text, key)
        self.mode_box.currentIndexChanged.connect(lambda _i: self._on_mode_changed())
        self.rule_box = QComboBox()
        # the rules' descriptions are long: sized by them, the box widened the retrieval dock and squeezed the
        # plots at 1280x720; they elide, the tooltip and the list say them whole
        self.rule_box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.rule_box.setMinimumContentsLength(12)
        self.rule_box.setToolTip("How an excerpt is matched: the tempo range a match may take and the cost it is "
                                 "ranked by (per query frame: a match's length does not count)")
        for rule in RULES:
            self.rule_box.addItem(rule.describe(), rule)
        self.rule_box.setEnabled(False)
        self.rule_box.setVisible(False)  # only excerpts have a rule: a disabled, cut box beside "whole documents"
        self.find_row = QHBoxLayout()
        self.find_row.addWidget(self.mode_box, 1)
        self.find_row.addWidget(self.rule_box, 1)
        self.table = ExcerptTable()
        self.table.hitSelected.connect(self.play)
        self.table.openRequested.connect(self.open_at)
        self.table.setVisible(False)
        listen(self.table, retrieval, self._on_retrieval)

    @property
    def mode(self) -> str:
        return self.mode_box.currentData()

    def set_mode(self, key: str) -> None:
        """Find ``"documents"`` (rank whole documents) or ``"excerpts"`` (the best excerpts of long takes)."""
        self.mode_box.setCurrentIndex(list(MODES).index(key))

    @property
    def rule(self) -> ExcerptRule:
        return self.rule_box.currentData()

    def set_rule(self, rule: ExcerptRule) -> None:
        """Choose one of :data:`RULES` for the next excerpt search."""
        self.rule_box.setCurrentIndex(RULES.index(rule))

    def _on_mode_changed(self) -> None:
        self.table.setVisible(self.mode == "excerpts")
        self.rule_box.setEnabled(self.mode == "excerpts")
        self.rule_box.setVisible(self.mode == "excerpts")
        self.modeChanged.emit(self.mode)

    @property
    def hits(self) -> tuple:
        """The excerpts shown (none before a search or after another library was opened)."""
        excerpts = self.retrieval.excerpts
        return excerpts.hits if excerpts is not None else ()

    def _on_retrieval(self, event: str, _value) -> None:
        if event == "excerpts":
            self.table.show_hits(list(self.hits))

    def search(self, query, description, collection, on_error) -> None:
        """Find the excerpts of ``collection`` for the query (cached ``query``, else built from ``description``)."""
        self.status.emit(f"finding excerpts in {len(collection)} documents …")
        rate = self.retrieval.library.library.rate
        options = SearchOptions("excerpts", rx.EXCERPTS_K, excerpt_tempo=self.rule.tempo, excerpt_cost=self.rule.cost)
        key = description.key
        self.tasks.start(self.searcher(description, collection, options, rate, query), on_error=on_error,
                         on_done=lambda found, k=key, c=collection: self._on_found(found, k, c),
                         what=description.what)

    def _on_found(self, found, key, collection) -> None:
        query, hits = found.query, found.hits
        self.retrieval.set_excerpts(Excerpts(tuple(hits), collection))
        self.retrieval.set_query(query)
        rule = found.options.excerpt_rule
        best = (f"best {hits[0].record.name} {hits[0].start_s:.2f}–{hits[0].end_s:.2f} s" if hits else
                rx.nothing_found(query, collection, rule))
        compared = query.describe()
        self.status.emit(f"{Path(query.name).name}: {len(hits)} excerpts by subsequence DTW ({rule.describe()}) on "
                         f"{rs.FEATURE_LABELS[collection.feature_set]}" + (f" ({compared})" if compared else "")
                         + f"; {best}")
        self.found.emit(key)

    def play(self, row: int) -> None:
        """Align the query with excerpt hit ``row`` and play both, the take from the excerpt's start."""
        excerpts, query = self.retrieval.excerpts, self.retrieval.query
        if query is None or excerpts is None or not 0 <= row < len(excerpts.hits):
            return
        hit, collection = excerpts.hits[row], excerpts.collection
        self.player.play_excerpt(query, hit, collection.sequences[hit.excerpt.document], collection.feature_set)

    def open_at(self, row: int) -> None:
        """Ask for excerpt hit ``row``'s take to be opened as the shown file, at the excerpt's start."""
        if 0 <= row < len(self.hits):
            hit = self.hits[row]
            self.openAtRequested.emit(hit.record.path, hit.start_s)
