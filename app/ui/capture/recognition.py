"""Runs live recognition for the capture panel: the Qt side of :mod:`app.state.capture.recognition`.

:class:`LiveRecognition` listens to the window's capture state (a device
streams, its body places) and retrieval state (the open library).  With both
it prepares a :class:`~app.state.capture.recognizer.LiveRecognizer` in a
worker, then a 0.1 s ``QTimer`` starts one
:func:`~app.state.capture.recognition.recognize_step` at a time in its own
:class:`~app.ui.workers.tasks.TaskRunner` (the project's one worker
mechanism), so the GUI thread only publishes the result.  The ranking itself
is made every 0.5 s of stream (the recogniser counts the samples); polling
five times as often only feeds the samples sooner, so a completed step is
published within ~0.1 s instead of waiting up to a whole period for the next
tick.  A tick that finds
the previous step still running does nothing: the next step takes every
sample since, so work never piles up.  A result computed for a library, a
feature set or a connection that has changed since is dropped (the runner
drops results of superseded tasks; a generation number catches the rest).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, QTimer

from app.state.capture import recognition as rec
from app.ui.workers.tasks import TaskRunner

POLL_MS = 100  # new samples are fed this often; rankings still come every step of stream time


class LiveRecognition(QObject):
    """Keeps ``state`` (a :class:`~app.state.capture.recognition.RecognitionState`) ranked while a device streams."""

    def __init__(self, capture_state, retrieval_state, state: rec.RecognitionState, parent: QObject | None = None):
        super().__init__(parent)
        self.capture, self.retrieval, self.state = capture_state, retrieval_state, state
        self.runner = TaskRunner(self)
        self.recognizer = None
        self.steps = 0  # steps whose result was published
        self._generation = 0
        self.timer = QTimer(self)
        self.timer.setInterval(min(POLL_MS, round(1000 * state.settings.step_s)))
        self.timer.timeout.connect(self.tick)
        self._unsubscribe = [capture_state.subscribe(self._on_change), retrieval_state.subscribe(self._on_change)]
        self.rebuild()

    def _on_change(self, event: str, _value) -> None:
        if event in ("connection", "sensors", "library"):
            self.rebuild()

    def set_feature_set(self, feature_set: str) -> None:
        """Rank with ``feature_set`` from now on (the view's choice)."""
        if feature_set != self.state.feature_set:
            self.state.set_feature_set(feature_set)
            self.rebuild()

    def rebuild(self) -> None:
        """Start over for the current device and library (or say what is missing)."""
        self._generation += 1
        self.runner.cancel()
        self.recognizer = None
        self.timer.stop()
        self.state.clear()
        opened = self.retrieval.library
        collections = getattr(opened, "collections", {}) or {}
        self.state.set_feature_set(rec.choose_feature_set(collections, self.state.feature_set))
        settings = self.state.settings
        if not collections:
            self.state.set_status(rec.NO_LIBRARY)
            return
        session = self.capture.connection
        if session is None or getattr(session, "buffer", None) is None or not self.capture.sensors:
            self.state.set_status(rec.NO_DEVICE.format(window=settings.window_s, step=settings.step_s))
            return
        self.state.set_status(f"preparing {opened.folder.name} ({self.state.feature_set}) and calibrating its "
                              f"'nothing known' thresholds on held-out demo performers …")
        generation = self._generation
        rate = session.configuration.sample_rate_hz
        collection, sensors = collections[self.state.feature_set], self.capture.sensors
        self.runner.start(lambda _task: rec.prepare(collection, opened.library.rate, rate, sensors, settings),
                          on_done=lambda r: self._on_prepared(r, generation),
                          on_error=self.state.set_status, what=str(opened.folder))

    def _on_prepared(self, recognizer, generation: int) -> None:
        if generation != self._generation:
            return
        self.recognizer = recognizer
        self.state.rejection = recognizer.rejection
        settings = self.state.settings
        self.state.set_status(f"ranking the last {settings.window_s:g} s every {settings.step_s:g} s against "
                              f"{len(recognizer.snippets)} snippets of {self.retrieval.library.folder.name}; a class "
                              f"is named only under its threshold (5 % false alarms on held-out performers)")
        self.timer.start()

    def tick(self) -> None:
        session = self.capture.connection
        if self.recognizer is None or self.runner.running or session is None or session.buffer is None:
            return
        generation = self._generation
        recognizer, buffer = self.recognizer, session.buffer
        self.runner.start(lambda _task: rec.recognize_step(recognizer, buffer),
                          on_done=lambda r: self._on_ranked(r, generation), on_error=self.state.set_status,
                          what="live recognition")

    def _on_ranked(self, rankings, generation: int) -> None:
        if generation == self._generation and rankings:
            self.steps += 1
            self.state.publish(rankings)

    def shutdown(self) -> None:
        self.timer.stop()
        self.runner.shutdown()
        for unsubscribe in self._unsubscribe:
            unsubscribe()
        self._unsubscribe = []
