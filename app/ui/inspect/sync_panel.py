"""Controls of the Xsens overlay: which recording, its time offset, and the automatic estimate."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QDoubleSpinBox, QHBoxLayout, QLabel, QPushButton, QWidget

from app.ui.session import Session

MAX_OFFSET_S = 3600.0


class SyncPanel(QWidget):
    """Offset spin box (seconds), *Estimate* (cross-correlation) and *Remove*."""

    def __init__(self, session: Session, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.source = QLabel()
        self.offset = QDoubleSpinBox()
        self.offset.setRange(-MAX_OFFSET_S, MAX_OFFSET_S)
        self.offset.setDecimals(3)
        self.offset.setSingleStep(0.01)
        self.offset.setSuffix(" s")
        self.offset.setKeyboardTracking(False)  # shift once per edit, not per digit typed
        self.offset.setToolTip("Xsens time t is drawn at mocap time t + offset")
        self.offset.valueChanged.connect(session.set_offset)
        self.estimate = QPushButton("Estimate")
        self.estimate.setToolTip("Estimate the offset by cross-correlating the acceleration magnitudes")
        self.estimate.clicked.connect(session.estimate_offset)
        self.remove = QPushButton("Remove")
        self.remove.setToolTip("Stop drawing the Xsens recording")
        self.remove.clicked.connect(lambda: session.set_measured(None))
        layout = QHBoxLayout(self)
        layout.setContentsMargins(4, 0, 4, 0)
        layout.addWidget(self.source, 1)
        layout.addWidget(QLabel("Offset"))
        layout.addWidget(self.offset)
        layout.addWidget(self.estimate)
        layout.addWidget(self.remove)
        session.measuredChanged.connect(self._on_session_measured)
        session.offsetChanged.connect(self._on_session_offset)
        self._on_session_measured()

    def _on_session_measured(self) -> None:
        overlay = self.session.overlay
        for widget in (self.offset, self.estimate, self.remove):
            widget.setEnabled(overlay is not None)
        if overlay is None:
            self.source.setText("Xsens overlay: none (File ▸ Open Xsens beside…)")
        else:
            self.source.setText(f"Xsens overlay: {Path(overlay.recording.provenance.source).name} "
                                f"(dashed)")
        self._on_session_offset(self.session.offset)

    def _on_session_offset(self, offset: float) -> None:
        self.offset.blockSignals(True)
        self.offset.setValue(offset)
        self.offset.blockSignals(False)
