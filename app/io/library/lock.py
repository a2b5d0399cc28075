"""One writer at a time per library: an advisory lock on ``LIB/.writer.lock``.

The lock is the operating system's (``fcntl.flock`` on POSIX, ``msvcrt.locking``
on Windows), so it is released when its holder exits in any way, a crash or
``kill -9`` included: a stale lock file never blocks a later run.  The holder
writes its process id and host into the file, so a second writer can say who
holds it.  The standard library has no cross-platform file lock; the small wrapper
over the two native calls is :func:`app.io.lock_files.try_lock`.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path
from typing import Iterator

from app.io.errors import MotionFileError
from app.io.lock_files import open_lock_file, try_lock

LOCK_NAME = ".writer.lock"


def _holder(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        text = ""
    return text[:80] or "another process"


@contextlib.contextmanager
def library_writer(folder: str | Path, *, wait: float = 0.0) -> Iterator[None]:
    """Hold the library's writer lock for the block.

    Parameters
    ----------
    folder : path
        The library folder (created if missing).
    wait : float
        Seconds to wait for another writer to finish before giving up (0: give up at once).

    Raises
    ------
    MotionFileError
        Another writer holds the lock (the message names its process), or the lock
        file cannot be made.
    """
    folder = Path(folder)
    path = folder / LOCK_NAME
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = open_lock_file(path)
    except OSError as exc:
        raise MotionFileError(folder, f"the library cannot be locked for writing ({exc.strerror or exc})") from None
    try:
        deadline = time.monotonic() + wait
        while not try_lock(fd):
            if time.monotonic() >= deadline:
                raise MotionFileError(folder, f"the library is being written by {_holder(path)}; "
                                              "wait until that run ends, then run xmodal index again")
            time.sleep(0.2)
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, f"xmodal index, pid {os.getpid()} on {socket.gethostname()}\n".encode())
        yield
    finally:
        os.close(fd)  # closing releases the lock
