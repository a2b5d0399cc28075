"""A results table whose columns fit its width: the retrieval panel's ranked and excerpt tables.

At 1280x720 the retrieval dock is ~450 px wide.  Each column gets the width of
its widest text (measured with the font, once per result); when the class
(HDM05 names run to 27 characters) and the file do not both fit, they share
what the other columns leave in proportion to those widths (the class down to
its header, the file to 8 ems).  The last column takes the rest, so no column sits
beyond the viewport and there is no horizontal scrolling unless the dock is
narrower than the minimum widths (issue 24, point 5).  A cut text is elided
(the file at its start, "…squat1Reps_037_120.amc": the take number shows, the actor has its own column) and the
rows' tooltips hold the full names.  Widening the dock gives the class its
full width again: the fit is redone whenever the viewport changes size.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QStyledItemDelegate, QTableView

FILE_MIN_EMS = 8  # the last column keeps room for ~8 wide characters ("…s_037_120.amc")


class ElideStart(QStyledItemDelegate):
    """Draws a cut text as "…end" (the view's own mode cuts every column the same way)."""

    def initStyleOption(self, option, index) -> None:  # noqa: N802 - Qt override
        super().initStyleOption(option, index)
        option.textElideMode = Qt.TextElideMode.ElideLeft


class FittedTable(QTableView):
    """A read-only, row-selecting table view whose columns fit the viewport (see the module).

    Parameters
    ----------
    shrink_column : int
        The column that gives up width first when the texts do not fit.
    """

    def __init__(self, shrink_column: int, parent=None):
        super().__init__(parent)
        self.shrink_column = shrink_column
        self._natural: list[int] = []  # per column but the last, px
        self._minimum: list[int] = []
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.setHorizontalScrollMode(QAbstractItemView.ScrollMode.ScrollPerPixel)
        self.verticalHeader().setVisible(False)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)  # no per-row measuring
        header = self.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)  # sized by fit_columns
        # not setStretchLastSection: a stretched last section never shrinks below its default 100 px

    def set_column_texts(self, headers, texts_per_column) -> None:
        """Measure the columns: ``headers`` (n,) names, ``texts_per_column`` (n,) iterables of cell texts.

        Widths from the font metrics: ``resizeColumnToContents`` asks the model for every role of every row
        through Python (~24 ms for 287 rows).
        """
        metrics, header_metrics = self.fontMetrics(), self.horizontalHeader().fontMetrics()
        padding = metrics.horizontalAdvance("MM")
        self._natural, self._minimum = [], []
        for col, texts in enumerate(texts_per_column):
            head = header_metrics.horizontalAdvance(headers[col]) + padding
            widest = max((metrics.horizontalAdvance(text) for text in texts), default=0) + padding
            self._natural.append(max(widest, head))
            self._minimum.append(head)
        self._minimum[-1] = max(self._minimum[-1], FILE_MIN_EMS * metrics.horizontalAdvance("M"))
        self.setItemDelegateForColumn(len(headers) - 1, ElideStart(self))
        self.fit_columns()

    def fit_columns(self) -> None:
        """Set the widths for the current viewport.

        The columns other than the shrinking one and the last get their natural widths; what is left is
        theirs when both fit, else shared in proportion to their natural widths (each at least its
        minimum), so a long class name never squeezes the file to "HDM…amc".  The last column takes the
        rest.
        """
        if not self._natural:
            return
        widths = list(self._natural)
        col, last = self.shrink_column, len(widths) - 1
        room = self.viewport().width() - sum(w for c, w in enumerate(widths) if c not in (col, last))
        if widths[col] + widths[last] > room:
            share = room * widths[col] / (widths[col] + widths[last])
            widths[col] = int(max(self._minimum[col], min(widths[col], share, room - self._minimum[last])))
        widths[last] = max(self._minimum[last], room - widths[col])  # the last takes what is left
        for c, width in enumerate(widths):
            if self.columnWidth(c) != width:
                self.setColumnWidth(c, width)

    def updateGeometries(self) -> None:  # noqa: N802 - Qt override: the viewport resized or a scroll bar came
        self.fit_columns()  # first: the scroll bars' ranges are set from the widths
        super().updateGeometries()
