"""A read-out of what is open and selected: file, kind, rate, the selected marker's
coordinates at the current frame, and how many markers are missing there."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFormLayout, QLabel, QWidget

from app.ui.session import Session


class InspectorPanel(QWidget):
    """Labels bound to the session; nothing here changes state."""

    def __init__(self, session: Session, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.file = QLabel("—")
        self.file.setWordWrap(True)
        self.kind = QLabel("—")
        self.kind.setWordWrap(True)
        self.selection = QLabel("none (click a marker)")
        self.coordinates = QLabel("—")
        self.coordinates.setWordWrap(True)  # "x … y … z … m" is wider than the dock at 1280x720
        self.missing = QLabel("—")
        self.missing.setWordWrap(True)
        self.setMaximumWidth(340)  # a read-out; the 3D view and the plots need the room
        for label in (self.file, self.kind, self.selection, self.coordinates, self.missing):
            label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        form = QFormLayout(self)
        form.addRow("File", self.file)
        form.addRow("Content", self.kind)
        form.addRow("Selected", self.selection)
        form.addRow("Position", self.coordinates)
        form.addRow("Missing", self.missing)
        session.motionChanged.connect(self._on_session_motion)
        session.selectionChanged.connect(lambda _label: self._on_session_frame(session.frame))
        session.frameChanged.connect(self._on_session_frame)

    def _on_session_motion(self) -> None:
        doc = self.session.document
        if doc is None:
            self.file.setText("—")
            self.kind.setText("—")
            return
        self.file.setText(doc.path.name)
        self.file.setToolTip(str(doc.path))
        body = f", {len(doc.body.labels)} points" if doc.body is not None else ""
        self.kind.setText(f"{doc.kind}{body}, {len(doc.sensor_names)} sensors, {doc.n_frames} frames "
                          f"at {doc.rate:g} Hz ({(doc.n_frames - 1) / doc.rate:.1f} s)")
        self._on_session_frame(self.session.frame)

    def _on_session_frame(self, frame: int) -> None:
        doc, label = self.session.document, self.session.selection
        if doc is None or doc.body is None:
            self.missing.setText("—")
            self.selection.setText("none")
            self.coordinates.setText("—")
            return
        gaps = ~np.isfinite(doc.body.points[frame]).all(axis=1)
        self.missing.setText(f"{int(gaps.sum())} of {len(gaps)} at this frame"
                             + (f": {', '.join(np.array(doc.body.labels)[gaps][:6])}" if gaps.any() else ""))
        if not label:
            self.selection.setText("none (click a marker)")
            self.coordinates.setText("—")
            return
        self.selection.setText(label)
        xyz = doc.body.points[frame, doc.body.labels.index(label)]
        self.coordinates.setText("missing (gap)" if not np.isfinite(xyz).all()
                                 else "x {:.3f}  y {:.3f}  z {:.3f} m".format(*xyz))
