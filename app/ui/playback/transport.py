"""Transport bar: play/pause, step, jump to start/end, speed, loop and a timeline.

Buttons take no keyboard focus so Space and the arrow keys always reach the
window's shortcuts (see :mod:`app.ui.window.actions`).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QDoubleSpinBox, QHBoxLayout, QLabel, QSlider, QStyle, QToolButton, QWidget

from app.ui.playback.clock import PlaybackClock
from app.ui.session import SPEED_RANGE, Session

READOUT_MIN_PX = 230


def _button(icon: QStyle.StandardPixmap, tip: str, slot) -> QToolButton:
    button = QToolButton()
    button.setIcon(button.style().standardIcon(icon))
    button.setToolTip(tip)
    button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
    button.clicked.connect(slot)
    return button


class TransportBar(QWidget):
    """Controls of the playback clock and the session's frame."""

    def __init__(self, session: Session, clock: PlaybackClock, parent: QWidget | None = None):
        super().__init__(parent)
        self.session, self.clock = session, clock
        icons = QStyle.StandardPixmap
        self.start_button = _button(icons.SP_MediaSkipBackward, "Jump to start (Home)", lambda: session.set_frame(0))
        self.back_button = _button(icons.SP_MediaSeekBackward, "Previous frame (←)", lambda: session.step(-1))
        self.play_button = _button(icons.SP_MediaPlay, "Play / pause (Space)", clock.toggle)
        self.forward_button = _button(icons.SP_MediaSeekForward, "Next frame (→)", lambda: session.step(1))
        self.end_button = _button(icons.SP_MediaSkipForward, "Jump to end (End)",
                                  lambda: session.set_frame(session.n_frames - 1))
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.slider.setToolTip("Timeline: drag to seek")
        self.slider.valueChanged.connect(session.set_frame)
        self.readout = QLabel()
        self.readout.setMinimumWidth(READOUT_MIN_PX)
        self._readout_frames = -1
        self.readout.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.speed = QDoubleSpinBox()
        self.speed.setRange(*SPEED_RANGE)
        self.speed.setSingleStep(0.1)
        self.speed.setDecimals(2)
        self.speed.setSuffix("×")
        self.speed.setToolTip("Playback speed")
        self.speed.setValue(session.options["speed"])
        self.speed.valueChanged.connect(lambda v: session.set_option("speed", v))
        self.loop = QCheckBox("Loop")
        self.loop.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.loop.setChecked(session.options["loop"])
        self.loop.toggled.connect(lambda v: session.set_option("loop", v))
        layout = QHBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        for w in (self.start_button, self.back_button, self.play_button, self.forward_button, self.end_button):
            layout.addWidget(w)
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.readout)
        layout.addWidget(QLabel("Speed"))
        layout.addWidget(self.speed)
        layout.addWidget(self.loop)
        session.motionChanged.connect(self._on_session_motion)
        session.frameChanged.connect(self._on_session_frame)
        session.optionChanged.connect(self._on_session_option)
        clock.playingChanged.connect(self._on_clock_playing)
        self._on_session_motion()

    def _on_session_motion(self) -> None:
        n = self.session.n_frames
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(n - 1, 0))
        self.slider.setValue(self.session.frame)
        self.slider.blockSignals(False)
        self.setEnabled(n > 0)
        self._on_session_frame(self.session.frame)

    def _on_session_frame(self, frame: int) -> None:
        self.slider.blockSignals(True)
        self.slider.setValue(frame)
        self.slider.blockSignals(False)
        n, rate = self.session.n_frames, self.session.rate
        text = f"frame {{}} / {n}   {{:7.3f}} s / {max(n - 1, 0) / rate:.3f} s"
        if n != self._readout_frames:  # room for the widest read-out of this file, so none is cut off
            self._readout_frames = n
            widest = self.readout.fontMetrics().horizontalAdvance(text.format(n, max(n - 1, 0) / rate))
            self.readout.setMinimumWidth(max(READOUT_MIN_PX, widest + 8))
        self.readout.setText(text.format(frame + 1 if n else 0, frame / rate))

    def _on_session_option(self, name: str, value) -> None:
        widget = {"speed": self.speed, "loop": self.loop}.get(name)
        if widget is not None:
            widget.blockSignals(True)
            widget.setValue(value) if name == "speed" else widget.setChecked(value)
            widget.blockSignals(False)

    def _on_clock_playing(self, playing: bool) -> None:
        icon = QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        self.play_button.setIcon(self.style().standardIcon(icon))
