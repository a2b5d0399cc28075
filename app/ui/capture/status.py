"""The status part of the capture panel: the device text, the live counters, the take's files, the last problem.

:class:`CaptureStatus` holds the four read-only views the capture panel
(:mod:`app.ui.capture.panel`) writes into as it connects, records and stops:

* ``info_text``: the connected device (ids, product codes, firmware, body places), every unit
  in view (:class:`FittingText`);
* ``counters``: frames, rate and drops, kept current by
  :class:`~app.ui.capture.preview.LivePreview`;
* ``files_view`` (``file_label`` inside): what the take wrote, in a box that
  scrolls and takes no height while there is nothing to list (:meth:`set_files`);
* ``message``: the last problem, in red (a lost port, a failed start).

Long texts wrap: they never widen the dock, whose width is fixed
(:data:`app.ui.capture.panel.PANEL_WIDTH_PX`).
"""

from __future__ import annotations

from PySide6.QtCore import QRect, Qt
from PySide6.QtWidgets import QLabel, QPlainTextEdit, QScrollArea, QSizePolicy, QVBoxLayout, QWidget

FILES_HEIGHT_PX = 64  # three lines of the take's files; the rest scroll (the live plots keep the height)
INFO_FONT_SCALE = 0.85
INFO_MAX_LINES = 12  # an Xbus Master with five MTx (about 9 wrapped lines) is listed whole; a longer bus scrolls


class FittingText(QPlainTextEdit):
    """Read-only text as tall as its (wrapped) lines, up to :data:`INFO_MAX_LINES`, then it scrolls.

    A fixed 80 px box showed 2 of the 5 units of the demo's Xbus Master (issue 24, point 4); the height
    follows the text and the width, so the rows below move down instead of the units being hidden.
    """

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setReadOnly(True)
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
        font = self.font()  # a unit's line ("2: 00300A11 MTx-49A53G25 firmware 2.5.1  → left lower arm") in one
        font.setPointSizeF(font.pointSizeF() * INFO_FONT_SCALE)  # row of the 400 px dock, not two
        self.setFont(font)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)  # until the cap: no width lost
        self.textChanged.connect(self._fit)
        # the laid-out text is the judge (the estimate below can wrap one word differently): the scroll
        # range of a plain text edit counts lines, so lines still hidden make the box that much taller
        self.verticalScrollBar().rangeChanged.connect(self._grow)

    def _lines_shown(self) -> int:
        frame = self._frame()
        return round((self.height() - frame) / self.fontMetrics().lineSpacing())

    def _frame(self) -> int:
        return int(2 * self.frameWidth() + 2 * self.document().documentMargin() + 2)

    def _show_lines(self, lines: int) -> None:
        shown = min(max(lines, 2), INFO_MAX_LINES)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded if lines > INFO_MAX_LINES
                                        else Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setFixedHeight(shown * self.fontMetrics().lineSpacing() + self._frame())

    def _fit(self) -> None:
        text = self.toPlainText() or self.placeholderText()
        metrics = self.fontMetrics()
        room = self.width() - 2 * self.frameWidth() - 2 * self.document().documentMargin() - 4  # the cursor
        height = metrics.boundingRect(QRect(0, 0, max(int(room), 40), 100_000), Qt.TextFlag.TextWordWrap,
                                      text).height()
        self._show_lines(round(height / metrics.lineSpacing()))

    def _grow(self, _minimum: int, maximum: int) -> None:
        if maximum > 0 and self._lines_shown() < INFO_MAX_LINES:
            self._show_lines(self._lines_shown() + maximum)

    def resizeEvent(self, event) -> None:  # noqa: N802 - Qt override: a new width rewraps the lines
        super().resizeEvent(event)
        if event.oldSize().width() != event.size().width():
            self._fit()


class CaptureStatus(QWidget):
    """Device text, counters, the take's files and the message line, one above the other.

    Parameters
    ----------
    parent
        The owning widget (the capture panel lays this box out).
    """

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.info_text = FittingText()
        self.info_text.setPlaceholderText("Connect to see the device ids, product codes, firmware and body places")
        self.counters = QLabel("not connected")
        self.file_label = QLabel("")
        self.file_label.setWordWrap(True)
        self.file_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.file_label.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.files_view = QScrollArea()  # the written files of a take scroll; they never push the panel longer
        self.files_view.setWidget(self.file_label)
        self.files_view.setWidgetResizable(True)
        self.files_view.setMaximumHeight(FILES_HEIGHT_PX)
        self.files_view.setFrameShape(QScrollArea.Shape.NoFrame)
        self.message = QLabel("")
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #a33;")
        for label in (self.counters, self.file_label, self.message):  # long texts wrap, never widen the dock
            label.setWordWrap(True)
            label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)  # lines up with the panel's other rows
        for widget in (self.info_text, self.counters, self.files_view, self.message):
            layout.addWidget(widget)
        self.set_files("")

    def set_files(self, text: str) -> None:
        """The take's files (one a line); the box takes no height while there is nothing to list."""
        self.file_label.setText(text)
        self.files_view.setVisible(bool(text))
