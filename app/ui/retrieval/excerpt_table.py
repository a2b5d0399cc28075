"""The excerpt hits of the retrieval panel: rank, distance, class, start–end (s), file; "Open at excerpt".

Shown instead of the ranked table when the panel finds excerpts of long takes
(:mod:`app.state.retrieval.excerpts`).  A chosen row is played against the
query (``hitSelected(row)``); "Open at excerpt" (button or the row's context
menu) asks for the take to be opened at the excerpt's start (``openRequested(row)``).
"""

from __future__ import annotations

from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QMenu, QPushButton, QVBoxLayout, QWidget

from app.state.retrieval.search import class_colour
from app.ui.retrieval.columns import FittedTable

COLUMNS = ("rank", "distance", "class", "start–end (s)", "file")
_RIGHT = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter


class ExcerptModel(QAbstractTableModel):
    """Row ``r`` is excerpt hit ``hits[r]`` (an :class:`~app.io.library.excerpt_search.ExcerptHit`)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.hits: list = []

    def set_hits(self, hits) -> None:
        self.beginResetModel()
        self.hits = list(hits)
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: N802 (Qt's name)
        return 0 if parent.isValid() else len(self.hits)

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: N802
        return 0 if parent.isValid() else len(COLUMNS)

    def text(self, row: int, col: int) -> str:
        hit = self.hits[row]
        return (str(row + 1), f"{hit.cost:.3f}", hit.record.label or "-",
                f"{hit.start_s:.2f}–{hit.end_s:.2f}", hit.record.name)[col]

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        row, col = index.row(), index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self.text(row, col)
        if role == Qt.ItemDataRole.BackgroundRole and col == 2:
            return QColor(*class_colour(self.hits[row].record.label))
        if role == Qt.ItemDataRole.TextAlignmentRole and col in (0, 1, 3):
            return int(_RIGHT.value)
        if role == Qt.ItemDataRole.ToolTipRole:  # the full names, whatever a narrow column cuts
            hit = self.hits[row]
            return (f"{hit.record.label or 'unlabelled'} · actor {hit.record.actor or '-'} · "
                    f"{hit.start_s:.2f}–{hit.end_s:.2f} s\n{hit.record.path}")
        return None

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if role == Qt.ItemDataRole.DisplayRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section]
        return None


class ExcerptTable(QWidget):
    """The excerpt hits and an "Open at excerpt" button for the selected one."""

    hitSelected = Signal(int)
    openRequested = Signal(int)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.model = ExcerptModel(self)
        self.view = FittedTable(shrink_column=2)  # the columns fit the panel, the class giving way first
        self.view.setModel(self.model)
        self.view.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.view.customContextMenuRequested.connect(self._context_menu)
        self.view.selectionModel().selectionChanged.connect(self._on_selection)
        self.open_button = QPushButton("Open at excerpt")
        self.open_button.setToolTip("Open the long take as the shown file, at the selected excerpt's start")
        self.open_button.setEnabled(False)
        self.open_button.clicked.connect(lambda: self.openRequested.emit(self.selected_row))
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.view, 1)
        layout.addWidget(self.open_button)

    @property
    def hits(self) -> list:
        return self.model.hits

    @property
    def selected_row(self) -> int:
        rows = self.view.selectionModel().selectedRows()
        return rows[0].row() if rows else -1

    def show_hits(self, hits) -> None:
        """Show ``hits`` (cheapest first)."""
        self.model.set_hits(hits)
        self.open_button.setEnabled(False)
        self.view.set_column_texts(COLUMNS, [[self.model.text(r, col) for r in range(len(self.hits))]
                                             for col in range(len(COLUMNS))])

    def row_count(self) -> int:
        return self.model.rowCount()

    def text(self, row: int, col: int) -> str:
        return self.model.text(row, col)

    def select_row(self, row: int) -> None:
        self.view.selectRow(row)

    def _on_selection(self, *_args) -> None:
        row = self.selected_row
        self.open_button.setEnabled(row >= 0)
        if row >= 0:
            self.hitSelected.emit(row)

    def _context_menu(self, pos) -> None:
        row = self.view.indexAt(pos).row()
        if row < 0:
            return
        menu = QMenu(self)
        menu.addAction("Open at excerpt", lambda: self.openRequested.emit(row))
        menu.exec(self.view.viewport().mapToGlobal(pos))
