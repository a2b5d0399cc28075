"""Open a lock file without following a link to somewhere else.

A lock file is truncated and rewritten by its holder (the process id goes in
it), so a ``.writer.lock`` that is a symbolic link would have its holder
overwrite the link's target, and a FIFO in its place would block or fail at the
lock call.  :func:`open_lock_file` opens with ``O_NOFOLLOW`` (a link is refused by
the kernel, with no window between a check and the open) and ``O_NONBLOCK``
(a FIFO cannot block the open), then refuses anything but a regular file.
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
