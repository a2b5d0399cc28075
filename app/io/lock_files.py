"""Open a lock file without following a link to somewhere else.

A lock file is truncated and rewritten by its holder (the process id goes in
it), so a ``.writer.lock`` that is a symbolic link would have its holder
overwrite the link's target, and a FIFO in its place would block or fail at the
lock call.  :func:`open_lock_file` opens with ``O_NOFOLLOW`` (a link is refused by
the kernel, with no window between a check and the open) and ``O_NONBLOCK``
(a FIFO cannot block the open), then refuses anything but a regular file.
:func:`try_lock` takes the operating system's lock on such a descriptor (``fcntl.flock`` on POSIX,
``msvcrt.locking`` on Windows): the kernel releases it when its holder exits in any way, ``kill -9``
included, so a lock file left behind by a dead process never blocks a later one.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from app.io.errors import MotionFileError


def open_lock_file(path: str | Path) -> int:
    """A read-write descriptor of the regular file ``path`` (created if missing).

    Raises
    ------
    MotionFileError
        ``path`` is a symbolic link, a FIFO, a folder or a device.
    OSError
        It cannot be opened or created (read-only folder, permissions).
    """
    path = Path(path)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as exc:
        if os.path.islink(path):
            raise MotionFileError(path, "the lock file is a symbolic link; it is not followed "
                                        "(remove it, then run again)") from None
        if os.path.isdir(path):
            raise MotionFileError(path, "the lock file is a folder; remove it, then run again") from None
        raise exc
    kind = os.fstat(fd).st_mode
    if not stat.S_ISREG(kind):
        os.close(fd)
        raise MotionFileError(path, "the lock file is not a regular file (a FIFO or device?); "
                                    "remove it, then run again")
    os.set_blocking(fd, True)
    return fd


def try_lock(fd: int) -> bool:
    """Take the exclusive lock on ``fd`` without waiting; False when another process holds it."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            return True
        except OSError:
            return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
