"""One-worker task runner: long work off the GUI thread, with progress, cancel and stale-result dropping.

The shape of Orange3's ``ConcurrentWidgetMixin``: a task is a plain callable
``fn(state, *args)`` into ``app.core``/``app.io`` that may call
``state.progress(done, total, message)`` and poll ``state.should_stop()``
(both plain callables, so the core stays Qt-free: pass them on as
``progress=state.progress, should_stop=state.should_stop``).  Starting a new
task asks the running one to stop; its result, when it arrives, is dropped.
Results and errors reach the caller's callbacks on the GUI thread (queued
signals).  :meth:`TaskRunner.shutdown` cancels and joins, so no thread outlives
the panel.
"""

from __future__ import annotations

import threading
from typing import Callable

from PySide6.QtCore import QCoreApplication, QObject, QThread, Signal

from app.ui.workers.file_loader import describe_failure


class TaskState:
    """What a running task sees: progress reporting and the stop request (thread-safe)."""

    def __init__(self, notify: Callable[[int, int, str], None]):
        self._stop = threading.Event()
        self._notify = notify

    def progress(self, done: int, total: int, message: str = "") -> None:
        """Report ``done`` of ``total`` steps (queued to the GUI thread)."""
        self._notify(int(done), int(total), str(message))

    def should_stop(self) -> bool:
        return self._stop.is_set()

    def request_stop(self) -> None:
        self._stop.set()


class _TaskThread(QThread):
    done = Signal(int, object)
    failed = Signal(int, str)
    progressed = Signal(int, int, int, str)

    def __init__(self, number: int, fn, args, what: str, discard, parent: QObject):
        super().__init__(parent)
        self.number, self.fn, self.args, self.what, self.discard = number, fn, args, what, discard
        self._discard_lock = threading.Lock()
        self.state = TaskState(lambda d, t, m: self.progressed.emit(self.number, d, t, m))

    def run(self) -> None:
        try:
            result = self.fn(self.state, *self.args)
        except Exception as exc:  # every failure becomes a message for the panel, never a traceback
            self.failed.emit(self.number, describe_failure(self.what, exc))
            return
        if self.state.should_stop():
            self.release(result)
        else:
            self.done.emit(self.number, result)

    def release(self, result) -> None:
        """Hand a result nobody wants to ``discard`` (close what it holds open), once."""
        with self._discard_lock:
            discard, self.discard = self.discard, None
        if discard is not None and result is not None:
            discard(result)


class TaskRunner(QObject):
    """Runs one task at a time; a newer task supersedes (cancels) the older one.

    Signals
    -------
    progress(done, total, message)
        Of the current task only.
    busyChanged(bool)
        Whether any worker thread is still running (a cancelled one may still be finishing).
    """

    progress = Signal(int, int, str)
    busyChanged = Signal(bool)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._threads: set[_TaskThread] = set()
        self._current: _TaskThread | None = None
        self._callbacks: dict[int, tuple] = {}
        self._next = 0

    @property
    def busy(self) -> bool:
        return bool(self._threads)

    @property
    def running(self) -> bool:
        """A task whose result is still wanted is running."""
        return self._current is not None

    def start(self, fn, *args, on_done: Callable | None = None, on_error: Callable[[str], None] | None = None,
              what: str = "task", discard: Callable | None = None) -> int:
        """Run ``fn(state, *args)`` in a worker; ``on_done(result)`` / ``on_error(message)`` on the GUI thread.

        ``what`` names the work in error messages (e.g. the file or folder).
        ``discard(result)`` receives a result that arrives after the task was
        cancelled (e.g. to close a port it opened).  Returns the task number.
        """
        self.cancel()
        self._next += 1
        thread = _TaskThread(self._next, fn, args, what, discard, self)
        thread.done.connect(self._on_thread_done)
        thread.failed.connect(self._on_thread_failed)
        thread.progressed.connect(self._on_thread_progress)
        thread.finished.connect(lambda t=thread: self._on_thread_finished(t))
        self._callbacks[self._next] = (on_done, on_error)
        was_busy = self.busy
        self._threads.add(thread)
        self._current = thread
        thread.start()
        if not was_busy:
            self.busyChanged.emit(True)
        return self._next

    def cancel(self) -> None:
        """Ask the current task to stop; whatever it returns is dropped."""
        if self._current is not None:
            self._current.state.request_stop()
            self._callbacks.pop(self._current.number, None)
            self._current = None

    def _is_current(self, number: int) -> bool:
        return self._current is not None and self._current.number == number

    def _on_thread_progress(self, number: int, done: int, total: int, message: str) -> None:
        if self._is_current(number):
            self.progress.emit(done, total, message)

    def _on_thread_done(self, number: int, result) -> None:
        callbacks = self._callbacks.pop(number, None)
        if self._is_current(number):
            self._current = None
        if callbacks is None:  # cancelled after it finished computing: stale
            thread = self.sender()
            if isinstance(thread, _TaskThread):
                thread.release(result)
        elif callbacks[0] is not None:
            callbacks[0](result)

    def _on_thread_failed(self, number: int, message: str) -> None:
        callbacks = self._callbacks.pop(number, None)
        if self._is_current(number):
            self._current = None
        if callbacks and callbacks[1] is not None:
            callbacks[1](message)

    def _on_thread_finished(self, thread: _TaskThread) -> None:
        self._threads.discard(thread)
        thread.deleteLater()
        if not self._threads:
            self.busyChanged.emit(False)

    def shutdown(self) -> None:
        """Cancel and wait for every worker (tasks check ``should_stop`` between steps)."""
        self.cancel()
        for thread in list(self._threads):
            thread.state.request_stop()
            thread.wait()
        # results emitted before the stop request are still queued: hand them to their discard
        QCoreApplication.sendPostedEvents(self)
        self._threads.clear()
        self._callbacks.clear()
