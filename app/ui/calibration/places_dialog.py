"""The "Device places…" dialog: which Xsens unit opened beside a take sits on which body place.

One row per device id (read from the exports' names), a combo of the take's
virtual sensors (or "(not compared)"), the match cost of the proposal
(:mod:`app.core.device_matching`: 0 is a perfect match) or a note that the
unit's samples duplicate another's; **Save…** writes the mapping as the
project's device mapping TOML (``resources/devices``).  A place given twice is
refused with a message.  Window-modal with ``open()``; the caller reads
:meth:`DevicePlacesDialog.mapping` when it is accepted.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFileDialog, QHeaderView, QLabel,
                               QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from app.io.device_mapping import write_device_mapping
from app.io.errors import MotionFileError

NOT_COMPARED = "(not compared)"


class DevicePlacesDialog(QDialog):
    """Device id -> body place among ``places`` for the units ``device_ids``.

    Parameters
    ----------
    device_ids : sequence of str
    places : sequence of str
        The virtual sensors of the shown take.
    mapping : dict
        Proposed or remembered device id -> place.
    costs, duplicates : dict
        Match cost per device; device -> the device whose samples it repeats.
    """

    def __init__(self, device_ids, places, mapping: dict, costs: dict | None = None,
                 duplicates: dict | None = None, remembered: bool = False, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle("Device places")
        self.device_ids, self.places = list(device_ids), list(places)
        costs, duplicates = costs or {}, duplicates or {}
        how = ("remembered for these devices" if remembered else
               "proposed by matching each unit's rate of turn and ĝ to the virtual sensors")
        self.note = QLabel(f"Body place of each Xsens unit ({how}); edit where it is wrong.")
        self.note.setWordWrap(True)
        self.table = QTableWidget(len(self.device_ids), 3)
        self.table.setHorizontalHeaderLabels(["device id", "body place", "match"])
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.combos: list[QComboBox] = []
        for row, did in enumerate(self.device_ids):
            self.table.setItem(row, 0, QTableWidgetItem(did))
            combo = QComboBox()
            combo.addItems([p.replace("_", " ") for p in self.places] + [NOT_COMPARED])
            place = mapping.get(did)
            combo.setCurrentIndex(self.places.index(place) if place in self.places else len(self.places))
            self.combos.append(combo)
            self.table.setCellWidget(row, 1, combo)
            text = (f"same samples as {duplicates[did]}" if did in duplicates else
                    f"cost {costs[did]:.2f}" if did in costs else "")
            self.table.setItem(row, 2, QTableWidgetItem(text))
        self.table.resizeColumnsToContents()
        self.problem = QLabel("")
        self.problem.setStyleSheet("color: #b00020")
        self.save_button = QPushButton("Save…")
        self.save_button.setToolTip("Write these places as a device mapping file ([[sensors]] device_id, name)")
        self.save_button.clicked.connect(self._save)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.addButton(self.save_button, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        for widget in (self.note, self.table, self.problem, buttons):
            layout.addWidget(widget)
        self.resize(520, 120 + 32 * len(self.device_ids))

    def mapping(self) -> dict[str, str]:
        """Device id -> place of the rows that have one."""
        out = {}
        for did, combo in zip(self.device_ids, self.combos):
            if combo.currentIndex() < len(self.places):
                out[did] = self.places[combo.currentIndex()]
        return out

    def set_place(self, device_id: str, place: str | None) -> None:
        row = self.device_ids.index(device_id)
        self.combos[row].setCurrentIndex(self.places.index(place) if place in self.places else len(self.places))

    def duplicates_problem(self) -> str:
        mapping = self.mapping()
        twice = sorted({p for p in mapping.values() if list(mapping.values()).count(p) > 1})
        return "; ".join(f"{p.replace('_', ' ')} is given to "
                         f"{' and '.join(d for d, q in mapping.items() if q == p)}" for p in twice)

    def _accept(self) -> None:
        problem = self.duplicates_problem()
        if problem:
            self.problem.setText(problem + ": every body place can hold one unit only")
            return
        self.accept()

    def _save(self) -> None:
        problem = self.duplicates_problem()
        if problem:
            self.problem.setText(problem)
            return
        path, _ = QFileDialog.getSaveFileName(self, "Save device places", str(Path.home() / "devices.toml"),
                                              "Device mappings (*.toml);;All files (*)")
        if path:
            self.save_to(path)

    def save_to(self, path) -> None:
        try:
            write_device_mapping(path, self.mapping(), title="xmodal device places")
            self.problem.setText(f"saved {path}")
        except MotionFileError as exc:
            self.problem.setText(str(exc))
