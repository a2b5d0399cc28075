"""The status part of the capture panel: the device text, the live counters, the take's files, the last problem.

:class:`CaptureStatus` holds the four read-only views the capture panel
(:mod:`app.ui.capture.panel`) writes into as it connects, records and stops:

* ``info_text``: the connected device (ids, product codes, firmware, body places);
* ``counters``: frames, rate and drops, kept current by
  :class:`~app.ui.capture.preview.LivePreview`;
* ``files_view`` (``file_label`` inside): what the take wrote, in a box that
  scrolls and takes no height while there is nothing to list (:meth:`set_files`);
* ``message``: the last problem, in red (a lost port, a failed start).

Long texts wrap: they never widen the dock, whose width is fixed
(:data:`app.ui.capture.panel.PANEL_WIDTH_PX`).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QPlainTextEdit, QScrollArea, QSizePolicy, QVBoxLayout, QWidget

FILES_HEIGHT_PX = 96
INFO_HEIGHT_PX = 80  # device ids of five MTx; more scroll (at 1280x720 the plots need the height)


class CaptureStatus(QWidget):
    """Device text, counters, the take's files and the message line, one above the other.

    Parameters
    ----------
    parent
        The owning widget (the capture panel lays this box out).
    """

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.info_text = QPlainTextEdit()
        self.info_text.setReadOnly(True)
        self.info_text.setMaximumHeight(INFO_HEIGHT_PX)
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
