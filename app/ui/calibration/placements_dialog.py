"""The "Sensor placements…" dialog: which placement set builds the open file's virtual sensors.

Lists the built-in sets (:mod:`app.io.placement_choice`) with whether the file's
markers fit each one, or which markers it lacks, and offers a placement TOML of
one's own.  Window-modal with ``open()``; :meth:`PlacementsDialog.chosen` is the
set when it is accepted.
"""

from __future__ import annotations

from PySide6.QtWidgets import (QDialog, QDialogButtonBox, QFileDialog, QLabel, QListWidget, QListWidgetItem,
                               QPushButton, QVBoxLayout, QWidget)

from app.core.placements import PlacementSet
from app.io.errors import MotionFileError
from app.io.placements import read_placements


def describe_choice(placements: PlacementSet, missing) -> str:
    if not missing:
        return f"{placements.name} — fits ({len(placements.names)} sensors)"
    shown = " ".join(missing[:6]) + (f" and {len(missing) - 6} more" if len(missing) > 6 else "")
    return f"{placements.name} — lacks {shown}"


class PlacementsDialog(QDialog):
    """Choose among ``choices`` ((PlacementSet, missing markers) pairs) or a TOML file."""

    def __init__(self, choices, current: str = "", labels=(), parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("Sensor placements")
        self.labels = tuple(labels)
        self.sets: list[PlacementSet] = []
        self.list = QListWidget()
        for placements, missing in choices:
            self._add(placements, missing, current)
        self.problem = QLabel("")
        self.problem.setWordWrap(True)
        self.file_button = QPushButton("From a file…")
        self.file_button.setToolTip("A placement TOML (copy resources/placements/hdm05_markers.toml to start)")
        self.file_button.clicked.connect(self._choose_file)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.addButton(self.file_button, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("Virtual sensors of this file are placed with:"))
        for widget in (self.list, self.problem, buttons):
            layout.addWidget(widget)
        self.resize(640, 300)

    def _add(self, placements: PlacementSet, missing, current: str) -> None:
        self.sets.append(placements)
        item = QListWidgetItem(describe_choice(placements, missing))
        self.list.addItem(item)
        if placements.name == current or (not current and not missing and self.list.currentRow() < 0):
            self.list.setCurrentItem(item)

    def chosen(self) -> PlacementSet | None:
        row = self.list.currentRow()
        return self.sets[row] if 0 <= row < len(self.sets) else None

    def add_file(self, path) -> bool:
        """Add and select the placement file ``path``; a broken file is a message naming it."""
        try:
            placements = read_placements(path)
        except MotionFileError as exc:
            self.problem.setText(str(exc))
            return False
        self._add(placements, placements.missing_markers(self.labels) if placements.kind == "markers" else (),
                  placements.name)
        self.list.setCurrentRow(len(self.sets) - 1)
        return True

    def _choose_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Sensor placements", "", "Placements (*.toml);;All files (*)")
        if path:
            self.add_file(path)

    def _accept(self) -> None:
        if self.chosen() is None:
            self.problem.setText("choose a placement set")
            return
        self.accept()
