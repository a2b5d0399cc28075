"""The retrieval panel's "Find: excerpts" mode: the k best excerpts of long takes, played and opened.

A mixin of :class:`~app.ui.retrieval.panel.RetrievalPanel` (it uses the
panel's library, query cache, task runners, status line and paired view), kept
apart so the panel stays about one thing.  The search runs
:func:`app.state.retrieval.excerpts.excerpt_worker` in the panel's search
runner (off the GUI thread; a newer search drops an older one's result); a
chosen excerpt is aligned by
:func:`~app.state.retrieval.excerpts.prepare_excerpt_pair` in the pair runner
and played in the paired view from the excerpt's start.  "Open at excerpt"
emits the panel's ``openAtRequested(path, seconds)``; the window opens the
take there (:meth:`~app.ui.window.file_controller.FileController.open_at`).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QComboBox, QHBoxLayout

from app.core.dtw.excerpt.rule import ExcerptRule
from app.state.retrieval import excerpts as rx
from app.state.retrieval import search as rs
from app.ui.retrieval.excerpt_table import ExcerptTable

MODES = {"documents": "whole documents", "excerpts": f"the {rx.EXCERPTS_K} best excerpts of long takes"}
#: The excerpt rules offered (docs/retrieval.md compares them), the default first.
RULES = [ExcerptRule(), ExcerptRule(2, "per-frame"), ExcerptRule(3, "normalized"), ExcerptRule(3, "accumulated"),
         ExcerptRule(2, "accumulated")]


class ExcerptMode:
    """Excerpt search for the panel: ``mode_box``, ``rule_box``, ``excerpts`` (the table) and the methods behind them.

    ``find_row`` holds the mode and rule selectors for the panel's form.
    """

    def build_excerpt_widgets(self) -> None:
        """Create the mode and rule selectors and the excerpt table (hidden until the mode is chosen)."""
        self.excerpt_hits: list = []
        self._excerpt_collection = None  # the collection the hits index (the feature set may change since)
        self.mode_box = QComboBox()
        self.mode_box.setToolTip("Rank whole documents, or find where in the library's (long) takes the "
                                 "query happens (subsequence DTW: free start and end)")
        for key, text in MODES.items():
            self.mode_box.addItem(text, key)
        self.mode_box.currentIndexChanged.connect(self._on_mode_changed)
        self.rule_box = QComboBox()
        self.rule_box.setToolTip("How an excerpt is matched: the tempo range a match may take and the cost it is "
                                 "ranked by (per query frame: a match's length does not count)")
        for rule in RULES:
            self.rule_box.addItem(rule.describe(), rule)
        self.rule_box.setEnabled(False)
        self.find_row = QHBoxLayout()
        self.find_row.addWidget(self.mode_box, 1)
        self.find_row.addWidget(self.rule_box, 1)
        self.excerpts = ExcerptTable()
        self.excerpts.hitSelected.connect(self.play_excerpt)
        self.excerpts.openRequested.connect(self.open_excerpt)
        self.excerpts.setVisible(False)

    @property
    def mode(self) -> str:
        return self.mode_box.currentData()

    @property
    def excerpt_rule(self) -> ExcerptRule:
        return self.rule_box.currentData()

    def set_excerpt_rule(self, rule: ExcerptRule) -> None:
        """Choose one of :data:`RULES` for the next excerpt search."""
        self.rule_box.setCurrentIndex(RULES.index(rule))

    def set_mode(self, key: str) -> None:
        """Find ``"documents"`` (rank whole documents) or ``"excerpts"`` (the best excerpts of long takes)."""
        self.mode_box.setCurrentIndex(list(MODES).index(key))

    def _on_mode_changed(self, _index: int) -> None:
        self.table.setVisible(self.mode == "documents")
        self.excerpts.setVisible(self.mode == "excerpts")
        self.rule_box.setEnabled(self.mode == "excerpts")
        for box in (self.class_box, self.actor_box):
            box.setEnabled(self.mode == "documents")  # the filters hide rows of a ranking; k excerpts are few

    def search_excerpts(self, query, make: tuple, collection, key, what: str) -> None:
        """Find the excerpts of ``collection`` for the query (cached ``query``, else made by ``make``)."""
        self.status.setText(f"finding excerpts in {len(collection)} documents …")
        self.search_tasks.start(rx.excerpt_worker, query, make, collection, rx.EXCERPTS_K, self.excerpt_rule,
                                on_error=self._error,
                                on_done=lambda r, k=key, c=collection: self._on_excerpts(r, k, c), what=what)

    def show_excerpts(self, hits, collection=None) -> None:
        """Show ``hits`` of ``collection`` (none: clear the table, e.g. for another library)."""
        self.excerpt_hits, self._excerpt_collection = list(hits), collection
        self.excerpts.show_hits(self.excerpt_hits)

    def _on_excerpts(self, result, key, collection) -> None:
        query, hits = result
        self._query_key = key
        self.show_excerpts(hits, collection)
        self.state.set_query(query)
        best = (f"best {hits[0].record.name} {hits[0].start_s:.2f}–{hits[0].end_s:.2f} s" if hits else
                rx.nothing_found(query, collection))
        compared = query.describe()
        rule = hits[0].rule.describe() if hits else "no hit"
        self.status.setText(f"{Path(query.name).name}: {len(hits)} excerpts by subsequence DTW ({rule}) on "
                            f"{rs.FEATURE_LABELS[self.feature_set]}" + (f" ({compared})" if compared else "")
                            + f"; {best}")
        self.rankingChanged.emit()

    def play_excerpt(self, row: int) -> None:
        """Align the query with excerpt hit ``row`` and play both, the take from the excerpt's start."""
        if self.query is None or self.paired is None or not 0 <= row < len(self.excerpt_hits):
            return
        hit, collection = self.excerpt_hits[row], self._excerpt_collection
        doc = self.session.document
        shown = doc if doc is not None and str(doc.path) == self.query.name else None
        self.status.setText(f"aligning with {hit.record.name} {hit.start_s:.2f}–{hit.end_s:.2f} s …")
        self.pair_tasks.start(rx.prepare_excerpt_pair, self.query, shown, self.query.name, hit,
                              collection.sequences[hit.excerpt.document], collection.feature_set,
                              self.opened.library.rate, on_done=self._on_pair_ready, on_error=self._error,
                              what=hit.record.path)

    def open_excerpt(self, row: int) -> None:
        """Ask for excerpt hit ``row``'s take to be opened as the shown file, at the excerpt's start."""
        if 0 <= row < len(self.excerpt_hits):
            hit = self.excerpt_hits[row]
            self.openAtRequested.emit(hit.record.path, hit.start_s)
