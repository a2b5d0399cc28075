"""Open files in a worker so a long file never freezes the window.

One :class:`~app.ui.workers.tasks.TaskRunner` per role (the shown file, the
overlay): the worker only reads and computes (immutable results, no Qt
objects); the result comes back on the GUI thread and is applied by whoever
listens.  A newer request of the same role makes older ones stale: their
results are dropped when they arrive.  :meth:`FileLoader.shutdown` waits for
running workers, so no thread outlives the window.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, Signal

from app.io.loader import load_motion
from app.state.document import load_document
from app.state.reconstruction_result import document_path
from app.ui.workers.failures import describe_failure
from app.ui.workers.tasks import TaskRunner

__all__ = ["MEASURED", "PRIMARY", "FileLoader", "describe_failure"]

PRIMARY = "primary"    # the file the window shows (mocap, or an Xsens recording alone)
MEASURED = "measured"  # an Xsens recording drawn over the primary file's virtual sensors


def _read(_state, role: str, path: Path, prepare):
    # a reconstruction result (its BVH, C3D or folder too) opens as its AMC (app.state.reconstruction_result)
    result = load_document(document_path(path)) if role == PRIMARY else load_motion(path)
    return prepare(result) if prepare is not None else result


class FileLoader(QObject):
    """Starts loads; emits ``loaded(role, path, result)`` or ``failed(role, path, message)``.

    ``result`` is a :class:`~app.state.document.MotionDocument` for :data:`PRIMARY`
    and the motion as read for :data:`MEASURED` (or what ``prepare`` made of it).
    """

    loaded = Signal(str, str, object)
    failed = Signal(str, str, str)
    busyChanged = Signal(bool)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.runners = {role: TaskRunner(self) for role in (PRIMARY, MEASURED)}
        for runner in self.runners.values():
            runner.busyChanged.connect(self._on_runner_busy)
        self._was_busy = False

    @property
    def busy(self) -> bool:
        return any(runner.busy for runner in self.runners.values())

    def load(self, path: str | Path, role: str = PRIMARY, prepare=None) -> None:
        """Start reading ``path`` in the background; ``prepare(result)``, if given, runs in the worker too."""
        path = Path(path)
        self.runners[role].start(_read, role, path, prepare, what=str(path),
                                 on_done=lambda result: self.loaded.emit(role, str(path), result),
                                 on_error=lambda message: self.failed.emit(role, str(path), message))

    def _on_runner_busy(self, _busy: bool) -> None:
        busy = self.busy
        if busy != self._was_busy:
            self._was_busy = busy
            self.busyChanged.emit(busy)

    def shutdown(self) -> None:
        """Wait for every running load (reading cannot be interrupted midway; files are read in seconds)."""
        for runner in self.runners.values():
            runner.shutdown()
