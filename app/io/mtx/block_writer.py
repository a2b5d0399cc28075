"""A writer thread of its own for a recording's exports, so that whoever drains the stream never touches the disk.

:meth:`Recorder.poll <app.io.mtx.recorder.Recorder.poll>` is called by the live
preview's 30 Hz tick on the GUI thread; the blocks it drains are handed to a
:class:`BlockWriter`, whose thread appends them to the exports in arrival order.
A full disk or a slow network folder then stalls this thread, never the window.
The queue is unbounded: the samples are in memory anyway until they are written,
and dropping any would lose data.
"""

from __future__ import annotations

import queue
import threading
from typing import Callable

_DONE = object()


class BlockWriter:
    """Runs ``write(item)`` for every :meth:`put` item, in order, in one thread of its own.

    Parameters
    ----------
    write : callable
        Called in the writer thread; an exception it raises stops the writing and is kept in
        :attr:`error` (the items that follow are dropped: the raw log still has them).
    name : str
        The thread's name.
    """

    def __init__(self, write: Callable[[object], None], name: str = "xmodal-export-writer"):
        self._write = write
        self._queue: queue.Queue = queue.Queue()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            try:
                if item is _DONE:
                    return
                if self.error is None:
                    self._write(item)
            except BaseException as exc:  # noqa: BLE001 - kept for the caller; the thread must not die silently
                self.error = exc
            finally:
                self._queue.task_done()

    def put(self, item) -> None:
        """Queue ``item`` for writing (returns at once)."""
        self._queue.put(item)

    def wait(self) -> None:
        """Return once everything put so far is written (or dropped after an error)."""
        self._queue.join()

    def close(self) -> None:
        """Write what is queued, then end the thread (idempotent)."""
        if self.thread.is_alive():
            self._queue.put(_DONE)
            self.thread.join()
