"""The settings form of the capture panel: port (with refresh and the demo device), baud, device kind,
rate, outputs and the recordings folder.  Only widgets; the panel reads :meth:`CaptureForm.request`."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (QCheckBox, QComboBox, QDoubleSpinBox, QFileDialog, QFormLayout, QHBoxLayout,
                               QLabel, QPushButton, QSizePolicy, QWidget)

from app.io.mtx.port import available_ports
from app.state.capture.device import BAUD_CHOICES, DEMO_PORT, OUTPUTS, CaptureRequest

KINDS = {"auto": None, "single MTx": False, "Xbus Master": True}


class CaptureForm(QWidget):
    """Port, baud rate, kind, rate, outputs, folder."""

    def __init__(self, out_root: Path, parent: QWidget | None = None):
        super().__init__(parent)
        self.out_root = Path(out_root)
        self.port_box = QComboBox()
        self.port_box.setEditable(True)  # a pyserial URL or a pty path can be typed in
        self.port_box.setToolTip("Serial port of the MTx / Xbus Master; 'demo device' runs the simulator")
        self.refresh_button = QPushButton("Refresh")
        self.refresh_button.setToolTip("List the serial ports again")
        self.refresh_button.clicked.connect(self.refresh_ports)
        ports = QHBoxLayout()
        ports.addWidget(self.port_box, 1)
        ports.addWidget(self.refresh_button)
        self.baud_box = QComboBox()
        self.baud_box.addItem("auto (search)", None)
        for baud in BAUD_CHOICES:
            self.baud_box.addItem(f"{baud} bd", baud)
        self.kind_box = QComboBox()
        self.kind_box.addItems(list(KINDS))
        self.kind_box.setToolTip("What is on the port; with the demo device: 'single MTx' simulates one unit, "
                                 "otherwise an Xbus Master with five")
        self.rate_box = QDoubleSpinBox()
        self.rate_box.setRange(1.0, 512.0)
        self.rate_box.setDecimals(0)
        self.rate_box.setValue(100.0)
        self.rate_box.setSuffix(" Hz")
        self.output_boxes = {}
        outputs = QHBoxLayout()
        for label in OUTPUTS:
            box = QCheckBox(label.split(" (")[0])
            box.setToolTip(label)
            box.setChecked(True)
            self.output_boxes[label] = box
            outputs.addWidget(box)
        self.folder_label = QLabel()
        self.folder_label.setWordWrap(True)
        folder_button = QPushButton("Folder…")
        folder_button.clicked.connect(self._choose_folder)
        folder = QHBoxLayout()
        folder.addWidget(self.folder_label, 1)
        folder.addWidget(folder_button)
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        form.addRow("Port:", ports)
        form.addRow("Baud rate:", self.baud_box)
        form.addRow("Device:", self.kind_box)
        form.addRow("Rate:", self.rate_box)
        form.addRow("Outputs:", outputs)
        form.addRow("Recordings:", folder)
        self.set_out_root(self.out_root)
        self.refresh_ports()
        for box in (self.port_box, self.baud_box, self.kind_box):  # long entries elide; the dock keeps its width
            box.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            box.setMinimumContentsLength(8)
        self.folder_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)

    def refresh_ports(self) -> None:
        """The demo device first, then every port the system lists."""
        current = self.port_box.currentText()
        self.port_box.clear()
        self.port_box.addItem(DEMO_PORT)
        self.port_box.addItems(available_ports())
        index = self.port_box.findText(current)
        self.port_box.setCurrentIndex(max(index, 0))

    def choose_port(self, port: str) -> None:
        """Choose ``port``, added to the list when missing (a ``replay: RECORDING`` port, a typed URL)."""
        if self.port_box.findText(port) < 0:
            self.port_box.addItem(port)
        self.port_box.setCurrentText(port)

    def set_out_root(self, folder: Path) -> None:
        self.out_root = Path(folder)
        self.folder_label.setText(str(self.out_root))

    def _choose_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Folder for recordings", str(self.out_root))
        if folder:
            self.set_out_root(Path(folder))

    @property
    def is_demo(self) -> bool:
        return self.port_box.currentText() == DEMO_PORT

    @property
    def demo_sensors(self) -> int:
        return 1 if self.kind_box.currentText() == "single MTx" else 5

    def output_mode(self) -> int:
        mode = 0
        for label, box in self.output_boxes.items():
            if box.isChecked():
                mode |= int(OUTPUTS[label])
        return mode

    def request(self, port: str | None = None) -> CaptureRequest:
        """The request for ``port`` (default: the chosen one)."""
        return CaptureRequest(port or self.port_box.currentText().strip(), self.baud_box.currentData(),
                              KINDS[self.kind_box.currentText()], float(self.rate_box.value()), self.output_mode())

    def lock(self, locked: bool) -> None:
        """No changes while a device is connected (what is shown is what is recorded)."""
        for widget in (self.port_box, self.refresh_button, self.baud_box, self.kind_box, self.rate_box,
                       *self.output_boxes.values()):
            widget.setEnabled(not locked)
