"""The ranked table of the retrieval panel: rank, distance, class, actor, file; class colours; filters.

Filtering hides rows (the ranks stay those of the whole library), so a filter
never needs a new search.  The rows come from a :class:`RankingModel`: a
whole HDM05 ranking (287 rows) is shown by swapping the model's arrays, where
creating 1,435 ``QTableWidgetItem`` took ~60 ms of the GUI thread after every
search (``benchmarks/bench_query_after_stop.py``).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt, Signal
from PySide6.QtGui import QColor

from app.state.retrieval.search import class_colour
from app.ui.retrieval.columns import FittedTable

COLUMNS = ("rank", "distance", "class", "actor", "file")
ALL = "(all)"
_RIGHT = Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter


class RankingModel(QAbstractTableModel):
    """One ranking: row ``r`` is document ``documents[r]`` of ``records`` at ``distances[r]``."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.documents = np.zeros(0, np.int64)
        self.distances = np.zeros(0)
        self.records: list = []
        self._colours: dict[str, QColor] = {}

    def set_ranking(self, indices, distances, records) -> None:
        self.beginResetModel()
        self.documents = np.asarray(indices, dtype=np.int64)
        self.distances = np.asarray(distances, dtype=float)
        self.records = list(records)
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: N802 (Qt's name)
        return 0 if parent.isValid() else len(self.documents)

    def columnCount(self, parent=QModelIndex()) -> int:  # noqa: N802
        return 0 if parent.isValid() else len(COLUMNS)

    def text(self, row: int, col: int) -> str:
        record = self.records[self.documents[row]]
        return (str(row + 1), f"{self.distances[row]:.3f}", record.label, record.actor, record.name)[col]

    def column_texts(self, col: int) -> set[str]:
        """The distinct texts of column ``col`` (for its width), without building every cell."""
        if col == 0:
            return {str(len(self.documents))}  # the widest rank is the last
        if col == 1:
            return {f"{d:.3f}" for d in self.distances}
        field = ("label", "actor", "name")[col - 2]
        return {getattr(self.records[doc], field) for doc in self.documents}

    def colour(self, label: str) -> QColor:
        if label not in self._colours:
            self._colours[label] = QColor(*class_colour(label))
        return self._colours[label]

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        row, col = index.row(), index.column()
        if role == Qt.ItemDataRole.DisplayRole:
            return self.text(row, col)
        if role == Qt.ItemDataRole.BackgroundRole and col == 2:
            return self.colour(self.records[self.documents[row]].label)
        if role == Qt.ItemDataRole.TextAlignmentRole and col < 2:
            return int(_RIGHT.value)
        if role == Qt.ItemDataRole.ToolTipRole:  # the full names, whatever a narrow column cuts
            record = self.records[self.documents[row]]
            return f"{record.label or 'unlabelled'} · actor {record.actor or '-'}\n{record.path}"
        return None

    def headerData(self, section, orientation, role=Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if role == Qt.ItemDataRole.DisplayRole and orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section]
        return None


class RankedTable(FittedTable):
    """Rows of one ranking; ``hitSelected(document index)`` when a row is chosen.

    The columns fit the panel's width, the class giving way first (:mod:`app.ui.retrieval.columns`).
    """

    hitSelected = Signal(int)

    def __init__(self, parent=None):
        super().__init__(shrink_column=2, parent=parent)
        self.ranking = RankingModel(self)
        self.setModel(self.ranking)
        self.selectionModel().selectionChanged.connect(self._on_selection)

    @property
    def documents(self) -> np.ndarray:
        return self.ranking.documents

    def show_ranking(self, indices, distances, records) -> None:
        """Show ``indices`` (k,) into ``records``, nearest first, with their ``distances``."""
        self.ranking.set_ranking(indices, distances, records)
        self.set_column_texts(COLUMNS, [self.ranking.column_texts(col) for col in range(len(COLUMNS))])

    def row_count(self) -> int:
        return self.ranking.rowCount()

    def text(self, row: int, col: int) -> str:
        """The text of cell ``(row, col)``."""
        return self.ranking.text(row, col)

    def class_colour(self, row: int) -> QColor:
        """The background of row ``row``'s class cell."""
        return self.ranking.data(self.ranking.index(row, 2), Qt.ItemDataRole.BackgroundRole)

    def apply_filter(self, label: str = ALL, actor: str = ALL) -> int:
        """Show only rows of class ``label`` and actor ``actor``; returns the rows shown."""
        shown = 0
        records = self.ranking.records
        for row, doc in enumerate(self.ranking.documents):
            record = records[doc]
            keep = (label == ALL or record.label == label) and (actor == ALL or record.actor == actor)
            self.setRowHidden(row, not keep)
            shown += keep
        return shown

    def visible_rows(self) -> list[int]:
        return [row for row in range(self.row_count()) if not self.isRowHidden(row)]

    def select_row(self, row: int) -> None:
        self.selectRow(row)

    def _on_selection(self, *_args) -> None:
        rows = self.selectionModel().selectedRows()
        if rows:
            self.hitSelected.emit(int(self.ranking.documents[rows[0].row()]))
