"""The "Body places…" dialog of the capture panel: which connected MTx sits on which body place.

One row per device of the bus (device id, product code, a combo of the paper's
five places or "device id" for a unit without a place), **Load…** / **Save…**
of a device mapping file (the project's ``resources/devices`` TOML format, see
:mod:`app.io.device_mapping`) and OK.  A place given twice is refused with a
message, in OK and in Save; a broken or foreign file is a message naming the
file.  The dialog is not modal-blocking (``open()``), so the preview goes on
behind it; the panel applies :meth:`PlacesDialog.mapping` when it is accepted.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFileDialog, QHBoxLayout, QHeaderView,
                               QLabel, QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from app.io.device_mapping import PLACES, duplicates_message, mapping_from_file, write_device_mapping
from app.io.errors import MotionFileError

NO_PLACE = "(none: named by device id)"
FILE_FILTER = "Device mappings (*.toml);;All files (*)"


def place_label(place: str) -> str:
    return place.replace("_", " ")


class PlacesDialog(QDialog):
    """Device id -> body place for the devices ``device_ids`` (bus order).

    Parameters
    ----------
    device_ids : sequence of str
        ``"00300A10"`` ...
    products : sequence of str or None
        Product codes, shown beside the ids.
    places : dict
        The current mapping (device id -> place).
    folder : path
        Where the file dialogs start.
    """

    def __init__(self, device_ids, products, places: dict[str, str], folder: Path | None = None,
                 parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("Body places")
        self.device_ids = [str(d).upper() for d in device_ids]
        self.folder = Path(folder) if folder else Path.home()
        self.table = QTableWidget(len(self.device_ids), 3)
        self.table.setHorizontalHeaderLabels(["device id", "product", "body place"])
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(2, QHeaderView.ResizeMode.Stretch)
        self.combos: list[QComboBox] = []
        for row, (did, product) in enumerate(zip(self.device_ids, products)):
            for col, text in enumerate((did, product or "?")):
                item = QTableWidgetItem(text)
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                self.table.setItem(row, col, item)
            combo = QComboBox()
            for place in PLACES:
                combo.addItem(place_label(place), place)
            combo.addItem(NO_PLACE, "")
            combo.currentIndexChanged.connect(self._check)
            self.table.setCellWidget(row, 2, combo)
            self.combos.append(combo)
        self.table.resizeColumnsToContents()
        rows = min(len(self.device_ids), 8)  # every row of a five-MTx bus visible without scrolling
        self.table.setMinimumHeight(self.table.horizontalHeader().sizeHint().height() + 2 * self.table.frameWidth()
                                    + rows * self.table.verticalHeader().defaultSectionSize())
        self.load_button = QPushButton("Load…")
        self.load_button.setToolTip("Read a device mapping file ([[sensors]] device_id, name)")
        self.load_button.clicked.connect(self._on_load_clicked)
        self.save_button = QPushButton("Save…")
        self.save_button.setToolTip("Write these places as a device mapping file")
        self.save_button.clicked.connect(self._on_save_clicked)
        self.message = QLabel("")
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #a33;")
        self.note = QLabel("")
        self.note.setWordWrap(True)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        files = QHBoxLayout()
        files.addWidget(self.load_button)
        files.addWidget(self.save_button)
        files.addStretch(1)
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("Where each connected MTx is worn (the recording's exports are named by it):"))
        layout.addWidget(self.table, 1)
        layout.addLayout(files)
        layout.addWidget(self.note)
        layout.addWidget(self.message)
        layout.addWidget(self.buttons)
        self.resize(520, self.sizeHint().height())
        self.set_mapping(places)

    # -- the mapping ----------------------------------------------------------------------------
    def mapping(self) -> dict[str, str]:
        """Device id -> place of every device that has one, bus order."""
        return {did: combo.currentData() for did, combo in zip(self.device_ids, self.combos) if combo.currentData()}

    def set_mapping(self, places: dict[str, str]) -> None:
        places = {str(k).upper(): v for k, v in places.items()}
        for did, combo in zip(self.device_ids, self.combos):
            index = combo.findData(places.get(did, ""))
            combo.setCurrentIndex(index if index >= 0 else combo.findData(""))
        self._check()

    def _check(self) -> str:
        """Say which place is given twice (or nothing); returns the problem."""
        problem = duplicates_message(self.mapping())
        self.message.setText(problem)
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(not problem)
        return problem

    def accept(self) -> None:  # noqa: D102 - refuses a place given twice
        if not self._check():
            super().accept()

    # -- files ----------------------------------------------------------------------------------
    def load_file(self, path) -> bool:
        """Apply the mapping file ``path``; a broken or foreign file leaves the rows and says why."""
        try:
            mapping = mapping_from_file(path, self.device_ids, self.mapping())
        except MotionFileError as exc:
            self.message.setText(str(exc))
            return False
        self.set_mapping(mapping)
        missing = [did for did in self.device_ids if did not in mapping]
        self.note.setText(f"loaded {path}" + (f"; it does not list {', '.join(missing)}" if missing else ""))
        return True

    def save_file(self, path) -> bool:
        """Write the rows to ``path`` (refused while a place is given twice)."""
        if self._check():
            return False
        try:
            write_device_mapping(path, self.mapping())
        except MotionFileError as exc:
            self.message.setText(str(exc))
            return False
        self.note.setText(f"saved {path}")
        return True

    def _on_load_clicked(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load body places", str(self.folder), FILE_FILTER)
        if path:
            self.folder = Path(path).parent
            self.load_file(path)

    def _on_save_clicked(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save body places", str(self.folder / "body_places.toml"),
                                              FILE_FILTER)
        if path:
            self.folder = Path(path).parent
            self.save_file(path)
