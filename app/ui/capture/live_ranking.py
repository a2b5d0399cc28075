"""The capture panel's "Live ranking": classes by distance and the best excerpts, updated every step.

:class:`LiveTabs` puts it beside the live plots and owns the
:class:`~app.ui.capture.recognition.LiveRecognition` that feeds it.

Subscribes to a :class:`~app.state.capture.recognition.RecognitionState`
through its Qt adapter (:class:`~app.ui.models.ModelSignals`) and shows what it
holds; the only thing it changes is the feature set, through
``featureSetChosen``.  With nothing to rank it says what to do (open a
library, connect a device).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QAbstractItemView, QComboBox, QHBoxLayout, QHeaderView, QLabel, QSizePolicy,
                               QTableWidget, QTableWidgetItem, QTabWidget, QVBoxLayout, QWidget)

from app.state.capture.recognition import RecognitionState
from app.state.retrieval.search import FEATURE_LABELS
from app.ui.capture.recognition import LiveRecognition
from app.ui.models import ModelSignals

CLASS_ROWS = 6


def _table(headers) -> QTableWidget:
    table = QTableWidget(0, len(headers))
    table.setHorizontalHeaderLabels(headers)
    table.verticalHeader().setVisible(False)
    table.verticalHeader().setDefaultSectionSize(22)  # six classes fit at 1280x720
    table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
    table.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
    table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
    for column in range(1, len(headers)):
        table.horizontalHeader().setSectionResizeMode(column, QHeaderView.ResizeMode.ResizeToContents)
    return table


class LiveRankingView(QWidget):
    """What the newest live ranking names ("nothing known" when no class is under its threshold), the ranked
    classes (DTW cost per frame beside each class's threshold: not a confidence) and the top excerpts."""

    featureSetChosen = Signal(str)

    def __init__(self, state, parent: QWidget | None = None):
        super().__init__(parent)
        self.state = state
        self.signals = ModelSignals(state, self)
        self.status = QLabel(state.status)
        self.status.setWordWrap(True)
        self.status.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.set_box = QComboBox()
        self.set_box.setToolTip("Feature set compared with the library")
        for key, label in FEATURE_LABELS.items():
            self.set_box.addItem(label, key)
        self.set_box.currentIndexChanged.connect(
            lambda _i: self.featureSetChosen.emit(self.set_box.currentData()))
        self.decision = QLabel("")  # what the newest update names, or "nothing known"
        self.decision.setWordWrap(True)
        self.decision.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.decision.setToolTip("A class is named only when its cost per frame is under its threshold, calibrated "
                                 "on held-out performers to hold 5 % false alarms; the cost is not a confidence")
        self.classes = _table(["class", "cost", "threshold"])
        self.excerpts = _table(["excerpt (library document)", "in it", "distance"])
        header = QHBoxLayout()
        header.addWidget(QLabel("Features:"))
        header.addWidget(self.set_box, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(header)
        layout.addWidget(self.status)
        layout.addWidget(self.decision)
        layout.addWidget(self.classes, 3)
        layout.addWidget(self.excerpts, 2)
        self.signals.changed.connect(self._on_state)
        self._show_feature_set(state.feature_set)
        self.show_ranking(state.ranking)

    def hasHeightForWidth(self) -> bool:  # noqa: N802 - Qt override
        # the wrapped status line would make the panel's scroll area size the whole panel by preferred
        # heights (tables and all) and scroll at 1280x720; the tables take the height there is instead
        return False

    def _on_state(self, event: str, value) -> None:
        if event == "ranking":
            self.show_ranking(value)
        elif event == "status":
            self.status.setText(value)
        elif event == "feature_set":
            self._show_feature_set(value)

    def _show_feature_set(self, feature_set) -> None:
        index = self.set_box.findData(feature_set)
        if index >= 0 and index != self.set_box.currentIndex():
            self.set_box.blockSignals(True)
            self.set_box.setCurrentIndex(index)
            self.set_box.blockSignals(False)

    def show_ranking(self, ranking) -> None:
        decision = ranking.decision if ranking is not None else None
        self.decision.setText(f"Now: {decision.text()}" if decision is not None else "")
        classes = ranking.classes[:CLASS_ROWS] if ranking is not None else ()
        limits = self.state.rejection.thresholds if self.state.rejection is not None else {}
        self.classes.setRowCount(len(classes))
        for row, (label, score) in enumerate(classes):
            self._set(self.classes, row, 0, label)
            self._set(self.classes, row, 1, f"{score:.3g}")
            self._set(self.classes, row, 2, f"{limits[label]:.3g}" if label in limits else "–")
        excerpts = ranking.excerpts if ranking is not None else ()
        self.excerpts.setRowCount(len(excerpts))
        for row, hit in enumerate(excerpts):
            self._set(self.excerpts, row, 0, hit.document, f"{hit.label}: matched {hit.stream_start_s:+.1f} … "
                                                            f"{hit.stream_end_s:+.1f} s before now")
            self._set(self.excerpts, row, 1, f"{hit.document_start_s:.1f}–{hit.document_end_s:.1f} s")
            self._set(self.excerpts, row, 2, f"{hit.score:.3g}")

    @staticmethod
    def _set(table: QTableWidget, row: int, column: int, text: str, tip: str = "") -> None:
        item = table.item(row, column)
        if item is None:
            item = QTableWidgetItem()
            if column:
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            table.setItem(row, column, item)
        item.setText(text)
        item.setToolTip(tip)

    @property
    def top_class(self) -> str | None:
        item = self.classes.item(0, 0) if self.classes.rowCount() else None
        return item.text() if item is not None else None


class LiveTabs(QTabWidget):
    """The capture panel's "Live signals" (``plots``) and "Live ranking" tabs, and the recognition behind them.

    The two share the panel's height instead of splitting it (at 1280x720 neither would have room).
    """

    def __init__(self, plots: QWidget, capture_state, retrieval_state, parent: QWidget | None = None):
        super().__init__(parent)
        self.state = RecognitionState()
        self.recognition = LiveRecognition(capture_state, retrieval_state, self.state, self)
        self.ranking_view = LiveRankingView(self.state)
        self.ranking_view.featureSetChosen.connect(self.recognition.set_feature_set)
        self.addTab(plots, "Live signals")
        self.addTab(self.ranking_view, "Live ranking")
        # the word-wrapped labels make the panel's scroll area size it by its preferred height, which the
        # plots' would push below the window at 1280x720: the tabs take the height that is left instead
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Ignored)
