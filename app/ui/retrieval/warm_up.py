"""The search kernels compiled in the background after the window's first paint.

:func:`app.state.retrieval.warmup.warm_up` on a task runner of its own: a fresh
install's first search then waits for nothing (or, asked for while the warm-up is
still running, for what is left of it, and the panel says so).  ``status(text)``
reports each step; the retrieval panel shows it while it has nothing else to say.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from app.state.retrieval.warmup import warm_up
from app.ui.workers.tasks import TaskRunner


class SearchWarmUp(QObject):
    """Runs the warm-up once; ``status(text)`` with each step, "" when done."""

    status = Signal(str)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.tasks = TaskRunner(self)
        self.tasks.progress.connect(lambda done, total, message: self.status.emit(f"{message} ({done}/{total})"
                                                                                 if done < total else ""))
        self.started = False

    @property
    def running(self) -> bool:
        return self.tasks.busy

    def start(self) -> None:
        """Start the warm-up (once per window)."""
        if not self.started:
            self.started = True
            self.tasks.start(lambda task: warm_up(task.progress, task.should_stop),
                             on_done=lambda _r: self.status.emit(""), on_error=lambda _m: self.status.emit(""),
                             what="search warm-up")

    def shutdown(self) -> None:
        self.tasks.cancel()
        self.tasks.shutdown()
