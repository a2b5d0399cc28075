"""Open files in a worker thread so a long file never freezes the window.

The worker only reads and computes (immutable results, no Qt objects); the
result travels back in a queued signal and is applied on the GUI thread by
whoever listens.  A newer request of the same role makes older ones stale: their
results are dropped when they arrive.  :meth:`FileLoader.shutdown` waits for
running workers, so no thread outlives the window.
"""

from __future__ import annotations

import threading
from pathlib import Path

from PySide6.QtCore import QObject, Qt, Signal

from app.io.errors import MotionFileError
from app.io.loader import load_motion
from app.state.document import load_document

PRIMARY = "primary"    # the file the window shows (mocap, or an Xsens recording alone)
MEASURED = "measured"  # an Xsens recording drawn over the primary file's virtual sensors


def describe_failure(path: str | Path, exc: BaseException) -> str:
    """A user-facing sentence for a failed open; names the file."""
    if isinstance(exc, MotionFileError):
        return str(exc)
    if isinstance(exc, (OSError, ValueError, KeyError)):
        detail = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        return f"{path}: {detail}"
    return f"{path}: unexpected error while reading ({type(exc).__name__}: {exc})"


class _LoadThread(threading.Thread):
    """Reads one file; reports through the loader's queued signals, touches no Qt object itself.

    A plain Python thread rather than a ``QThread``: with Python code running in ``QThread.run``
    the test suite stalled now and then (workers waiting for the GIL for minutes while the GUI
    thread kept running), which never happened with threads Python manages itself.
    """

    def __init__(self, request: int, role: str, path: Path, loader: "FileLoader"):
        super().__init__(name=f"xmodal-load-{request}", daemon=True)
        self.request, self.role, self.path, self.loader = request, role, path, loader

    def run(self) -> None:
        try:
            result = load_document(self.path) if self.role == PRIMARY else load_motion(self.path)
        except Exception as exc:  # every failure becomes a message, never a traceback in the GUI
            self.loader._failed_in_worker.emit(self.request, self.role, str(self.path),
                                               describe_failure(self.path, exc))
        else:
            self.loader._done_in_worker.emit(self.request, self.role, str(self.path), result)
        finally:
            self.loader._finished_in_worker.emit(self.request)


class FileLoader(QObject):
    """Starts loads; emits ``loaded(role, path, result)`` or ``failed(role, path, message)``.

    ``result`` is a :class:`~app.state.document.MotionDocument` for :data:`PRIMARY`
    and the motion as read for :data:`MEASURED`.
    """

    loaded = Signal(str, str, object)
    failed = Signal(str, str, str)
    busyChanged = Signal(bool)
    # emitted from the worker threads; queued, so the slots run on the GUI thread
    _done_in_worker = Signal(int, str, str, object)
    _failed_in_worker = Signal(int, str, str, str)
    _finished_in_worker = Signal(int)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self._latest: dict[str, int] = {}
        self._threads: dict[int, _LoadThread] = {}
        self._next = 0
        queued = Qt.ConnectionType.QueuedConnection
        self._done_in_worker.connect(self._on_thread_done, queued)
        self._failed_in_worker.connect(self._on_thread_failed, queued)
        self._finished_in_worker.connect(self._on_thread_finished, queued)

    @property
    def busy(self) -> bool:
        return bool(self._threads)

    def load(self, path: str | Path, role: str = PRIMARY) -> None:
        """Start reading ``path`` in the background."""
        self._next += 1
        self._latest[role] = self._next
        thread = _LoadThread(self._next, role, Path(path), self)
        was_busy = self.busy
        self._threads[self._next] = thread
        thread.start()
        if not was_busy:
            self.busyChanged.emit(True)

    def _on_thread_done(self, request: int, role: str, path: str, result) -> None:
        if self._latest.get(role) == request:
            self.loaded.emit(role, path, result)

    def _on_thread_failed(self, request: int, role: str, path: str, message: str) -> None:
        if self._latest.get(role) == request:
            self.failed.emit(role, path, message)

    def _on_thread_finished(self, request: int) -> None:
        thread = self._threads.pop(request, None)
        if thread is not None:
            thread.join()  # it has emitted its last signal; this returns at once
            if not self._threads:
                self.busyChanged.emit(False)

    def shutdown(self) -> None:
        """Wait for every running load (reading cannot be interrupted midway; files are read in seconds)."""
        for thread in list(self._threads.values()):
            thread.join()
        self._threads.clear()
