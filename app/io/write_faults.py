"""Faults of the disk under a writer (full, read-only, no permission) as one line, and space reserved
before a file is memory-mapped.

A writer meets these deep inside numpy, SQLite or the standard library; they are the user's to fix
(free space, another folder), not bugs, so :func:`fault_message` turns them into the usual
``FILE: problem`` line (exit 2) wherever they surface.  Every writer goes through
:mod:`app.io.atomic` or writes under a temporary name, so what existed is left as it was.

A page of a memory-mapped file that the file system cannot back when it is first written kills
the process with SIGBUS (the ``index`` of a nearly full disk); :func:`preallocate` makes the file
system reserve every block first (``posix_fallocate``), so a full disk is an ``OSError`` then.
"""

from __future__ import annotations

import errno
import os
import re
import sqlite3
from pathlib import Path

from app.io.errors import MotionFileError

WRITE_FAULTS = {errno.ENOSPC: "the disk is full", errno.EROFS: "the file system is read-only",
                errno.EACCES: "no permission to write there", errno.EPERM: "no permission to write there",
                errno.EDQUOT: "the disk quota is used up", errno.EFBIG: "the file would be too large",
                errno.ENAMETOOLONG: "the name is too long for the file system"}
_TEMPORARY = re.compile(r"^\.(.+)\.[A-Za-z0-9_]{8}\.part(?:ial)?(?:\.npz)?$")  # app.io.atomic's names
_SQLITE_FAULTS = ("database or disk is full", "readonly database", "disk i/o error", "unable to open database")


def _chain(exc: BaseException):
    seen = 0
    while exc is not None and seen < 8:
        yield exc
        exc = exc.__cause__ or exc.__context__
        seen += 1


def fault_message(exc: BaseException, where: str | Path | None = None) -> str | None:
    """``FILE: cannot be written (reason)`` when ``exc`` (or what caused it) is a disk fault, else None.
    ``where`` names the output when the error itself names no file."""
    for item in _chain(exc):
        if isinstance(item, OSError) and item.errno in WRITE_FAULTS:
            name = str(item.filename or where or "the output")
            temporary = _TEMPORARY.match(Path(name).name)
            if temporary:  # the temporary file is gone; the user knows the file it was for
                name = str(Path(name).with_name(temporary.group(1)))
            return str(MotionFileError(name, f"cannot be written: {WRITE_FAULTS[item.errno]} "
                                             f"({item.strerror or item}); nothing that existed was changed"))
        if isinstance(item, sqlite3.OperationalError) and any(f in str(item).lower() for f in _SQLITE_FAULTS):
            return str(MotionFileError(where or "the library catalog", f"cannot be written ({item}); "
                                                                      "nothing that existed was changed"))
    return None


def preallocate(path: str | Path, shown: str | Path | None = None) -> None:
    """Reserve the blocks of ``path`` up to its size, so writing through a memory map cannot fault.

    Raises
    ------
    OSError
        ``ENOSPC`` naming ``shown`` (default ``path``; a temporary file is better named by its target)
        when the file system cannot hold the file.
    """
    if not hasattr(os, "posix_fallocate"):
        return  # Windows and macOS: mapped writes there fail with an error, not a signal
    fd = os.open(path, os.O_RDWR)
    try:
        size = os.fstat(fd).st_size
        if size:
            os.posix_fallocate(fd, 0, size)
    except OSError as exc:
        if exc.errno in (errno.EINVAL, errno.EOPNOTSUPP):
            return  # a file system without fallocate (glibc emulates it where it can)
        raise OSError(exc.errno, exc.strerror, str(shown or path)) from None
    finally:
        os.close(fd)


def check_output_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and its parents) and make sure a file can be created in it, so that a
    command that computes for minutes before it writes says at once when it could not write.

    Raises
    ------
    MotionFileError
        Naming ``folder`` and the fault (read-only, full, no permission).
    """
    import tempfile

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".xmodal-probe-"):
            pass
    except OSError as exc:
        reason = WRITE_FAULTS.get(exc.errno, exc.strerror or str(exc))
        raise MotionFileError(folder, f"cannot be written: {reason}") from None
    return folder
