"""Playback that keeps to the wall clock at the data's rate.

The frame shown is always computed from elapsed time, ``anchor_frame +
floor(elapsed × rate × speed)``, never by adding one per tick.  When rendering is
slower than the data, frames are skipped (counted in :attr:`PlaybackClock.dropped`)
and the motion still takes its real duration; it never drifts slower.

A seek by anyone else (a slider drag, a cursor drag, a step) re-anchors the clock
at the new frame, so playback carries on from there.
"""

from __future__ import annotations

import math
import time

from PySide6.QtCore import QObject, Qt, QTimer, Signal

from app.ui.session import Session

MAX_TICK_HZ = 60.0  # most screens refresh at 60 Hz: ticking faster renders frames nobody sees


class PlaybackClock(QObject):
    """Plays the session's document; ``playingChanged(bool)`` reports start/stop."""

    playingChanged = Signal(bool)

    def __init__(self, session: Session, parent: QObject | None = None, *, clock=time.perf_counter):
        super().__init__(parent)
        self._session = session
        self._clock = clock
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._on_timer_tick)
        self._anchor_time = 0.0
        self._anchor_frame = 0
        self._own_frame = -1
        self.ticks = 0      # timer ticks that showed a new frame
        self.dropped = 0    # frames skipped because a tick came late
        session.frameChanged.connect(self._on_session_frame)
        session.optionChanged.connect(self._on_session_option)
        session.motionChanged.connect(self.pause)

    @property
    def playing(self) -> bool:
        return self._timer.isActive()

    def play(self) -> None:
        """Start from the current frame (from the start if at the end and not looping)."""
        session = self._session
        if self.playing or session.n_frames < 2:
            return
        if session.frame >= session.n_frames - 1:
            session.set_frame(0)
        self.ticks = self.dropped = 0
        self._reanchor(session.frame)
        step_hz = min(session.rate * session.options["speed"], MAX_TICK_HZ)
        self._timer.start(max(1, int(1000.0 / step_hz)))
        self.playingChanged.emit(True)

    def pause(self) -> None:
        if self.playing:
            self._timer.stop()
            self.playingChanged.emit(False)

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def _reanchor(self, frame: int) -> None:
        self._anchor_time = self._clock()
        self._anchor_frame = frame
        self._own_frame = frame

    def _on_session_frame(self, frame: int) -> None:
        if self.playing and frame != self._own_frame:
            self._reanchor(frame)

    def _on_session_option(self, name: str, _value) -> None:
        if name == "speed" and self.playing:  # keep the current frame, continue at the new speed
            self._reanchor(self._session.frame)
            self._timer.setInterval(max(1, int(1000.0 / min(self._session.rate * _value, MAX_TICK_HZ))))

    def _on_timer_tick(self) -> None:
        session = self._session
        n = session.n_frames
        elapsed = self._clock() - self._anchor_time
        target = self._anchor_frame + math.floor(elapsed * session.rate * session.options["speed"] + 1e-9)
        if target >= n:
            if not session.options["loop"]:
                self._own_frame = n - 1
                session.set_frame(n - 1)
                self.pause()
                return
            target %= n
        if target == self._own_frame:
            return
        skipped = (target - self._own_frame) % n - 1
        self.dropped += max(skipped, 0)
        self.ticks += 1
        self._own_frame = target
        session.set_frame(target)
