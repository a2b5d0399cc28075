"""Controls of the Xsens overlay: which recording, its time offset, and the automatic estimate.

While the plots show a connected device's live stream (the capture state's
``live_front``) the header says so and the overlay's controls are disabled: the
overlay is not drawn then, and an offset or estimate would act on curves not shown.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QDoubleSpinBox, QGridLayout, QLabel, QPushButton, QSizePolicy, QVBoxLayout, QWidget

from app.state.capture.live_feed import LIVE_WINDOW_S
from app.state.capture.model import CaptureState
from app.ui.session import Session

MAX_OFFSET_S = 3600.0


class SyncPanel(QWidget):
    """Offset spin box (seconds), *Estimate* (cross-correlation) and *Remove*.

    Parameters
    ----------
    session : Session
    capture : CaptureState, optional
        While its stream is in the plots (``live_front``) the header describes it and the controls are off.
    """

    def __init__(self, session: Session, capture: CaptureState | None = None, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.capture = capture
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
        self.source.setWordWrap(True)  # a long file name wraps; it never widens the plots' dock
        self.source.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        controls = QGridLayout()  # two short rows: the plots' dock stays narrow enough for a laptop screen
        controls.addWidget(QLabel("Offset"), 0, 0)
        controls.addWidget(self.offset, 0, 1)
        controls.addWidget(self.estimate, 1, 0)
        controls.addWidget(self.remove, 1, 1)
        controls.setColumnStretch(1, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 0, 4, 0)
        layout.addWidget(self.source)
        layout.addLayout(controls)
        session.measuredChanged.connect(self._on_session_measured)
        session.offsetChanged.connect(self._on_session_offset)
        if capture is not None:
            unsubscribe = capture.subscribe(lambda event, _v: self._on_session_measured()
                                            if event in ("live_front", "connection") else None)
            self.destroyed.connect(lambda *_: unsubscribe())
        self._on_session_measured()

    @property
    def live(self) -> bool:
        """The plots show a live stream, not the open file and its overlay."""
        return self.capture is not None and self.capture.live_front

    def _on_session_measured(self) -> None:
        overlay = self.session.overlay
        for widget in (self.offset, self.estimate, self.remove):
            widget.setEnabled(overlay is not None and not self.live)
        if self.live:
            port = getattr(self.capture.connection, "port_name", "the device")
            self.source.setText(f"Live stream of {port}: the newest {LIVE_WINDOW_S:.0f} s, solid "
                                f"(the open file and its overlay come back after a take or at Disconnect)")
        elif overlay is None:
            self.source.setText("Measured overlay: none (File ▸ Open Xsens beside…)" + self._still_streaming())
        else:
            self.source.setText(f"Measured overlay: {Path(overlay.recording.provenance.source).name} "
                                f"(dashed)" + self._still_streaming())

    def _still_streaming(self) -> str:
        """After a take came to the front the device still streams: say where it went."""
        if self.capture is None or self.capture.connection is None:
            return ""
        return " · the device streams on in the capture panel (Capture ▸ Show the live stream)"
        self._on_session_offset(self.session.offset)

    def _on_session_offset(self, offset: float) -> None:
        self.offset.blockSignals(True)
        self.offset.setValue(offset)
        self.offset.blockSignals(False)
