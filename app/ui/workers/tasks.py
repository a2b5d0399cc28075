"""The one worker mechanism: long work off the GUI thread, with progress, cancel and stale-result dropping.

The shape of Orange3's ``ConcurrentWidgetMixin``: a task is a plain callable
``fn(state, *args)`` into ``app.core``/``app.io``/``app.state`` that may call
``state.progress(done, total, message)`` and poll ``state.should_stop()``
(both plain callables, so the layers below stay Qt-free: pass them on as
``progress=state.progress, should_stop=state.should_stop``).  Starting a new
task asks the running one to stop; its result, when it arrives, is dropped (and
handed to ``discard``, e.g. to close a port it opened).  Results and errors
reach the caller's callbacks on the GUI thread (queued signals).
:meth:`TaskRunner.shutdown` cancels and joins, so no thread outlives the panel.
File loads (:mod:`app.ui.workers.file_loader`) run on the same runners.

Workers are plain Python threads rather than ``QThread``: with Python code in
``QThread.run`` the test suite stalled now and then (workers waiting for the GIL
for minutes while the GUI thread kept running), which never happened with
threads Python manages itself.  A worker touches no Qt object except the
runner's signals, which Qt queues to the GUI thread.
"""

from __future__ import annotations

import threading
from typing import Callable

from PySide6.QtCore import QCoreApplication, QObject, Qt, Signal

from app.ui.workers.failures import describe_failure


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


class _Task:
    """One run of ``fn`` in its own thread; reports through the runner's queued signals only."""

    def __init__(self, number: int, fn, args, what: str, discard, runner: "TaskRunner"):
        self.number, self.fn, self.args, self.what, self.discard = number, fn, args, what, discard
        self._discard_lock = threading.Lock()
        self.state = TaskState(lambda d, t, m: runner._progressed.emit(number, d, t, m))
        self.thread = threading.Thread(target=self._run, args=(runner,), name=f"xmodal-task-{number}", daemon=True)

    def _run(self, runner: "TaskRunner") -> None:
        try:
            result = self.fn(self.state, *self.args)
        except Exception as exc:  # every failure becomes a message for the panel, never a traceback
            runner._failed.emit(self.number, describe_failure(self.what, exc))
        else:
            if self.state.should_stop():
                self.release(result)
            else:
                runner._done.emit(self.number, result)
        finally:
            runner._finished.emit(self.number)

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
    # emitted from the worker threads; queued, so the slots run on the GUI thread
    _done = Signal(int, object)
    _failed = Signal(int, str)
    _progressed = Signal(int, int, int, str)
    _finished = Signal(int)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._tasks: dict[int, _Task] = {}
        self._current: _Task | None = None
        self._callbacks: dict[int, tuple] = {}
        self._next = 0
        queued = Qt.ConnectionType.QueuedConnection
        self._done.connect(self._on_done, queued)
        self._failed.connect(self._on_failed, queued)
        self._progressed.connect(self._on_progress, queued)
        self._finished.connect(self._on_finished, queued)

    @property
    def busy(self) -> bool:
        return bool(self._tasks)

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
        task = _Task(self._next, fn, args, what, discard, self)
        self._callbacks[self._next] = (on_done, on_error)
        was_busy = self.busy
        self._tasks[self._next] = task
        self._current = task
        task.thread.start()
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

    def _on_progress(self, number: int, done: int, total: int, message: str) -> None:
        if self._is_current(number):
            self.progress.emit(done, total, message)

    def _on_done(self, number: int, result) -> None:
        callbacks = self._callbacks.pop(number, None)
        if self._is_current(number):
            self._current = None
        if callbacks is None:  # cancelled after it finished computing: stale
            task = self._tasks.get(number)
            if task is not None:
                task.release(result)
        elif callbacks[0] is not None:
            callbacks[0](result)

    def _on_failed(self, number: int, message: str) -> None:
        callbacks = self._callbacks.pop(number, None)
        if self._is_current(number):
            self._current = None
        if callbacks and callbacks[1] is not None:
            callbacks[1](message)

    def _on_finished(self, number: int) -> None:
        task = self._tasks.pop(number, None)
        if task is not None:
            task.thread.join()  # it has emitted its last signal; this returns at once
            if not self._tasks:
                self.busyChanged.emit(False)

    def shutdown(self) -> None:
        """Cancel and wait for every worker (tasks check ``should_stop`` between steps)."""
        self.cancel()
        for task in list(self._tasks.values()):
            task.state.request_stop()
            task.thread.join()
        # results emitted before the stop request are still queued: hand them to their discard
        QCoreApplication.sendPostedEvents(self)
        for task in self._tasks.values():
            task.discard = None
        self._tasks.clear()
        self._callbacks.clear()
