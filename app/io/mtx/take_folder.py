"""A take folder reserved atomically, so two recorders started together never share one.

Looking for a free name and then creating files in it is a race: a second
``xmodal record --out race`` started while the first is still opening its port
finds ``race`` empty, takes it too and truncates the first one's exports.  The
reservation is therefore made by the file system, which lets only one process
succeed: :func:`os.mkdir` of a new folder, or, for an empty folder that exists
already, creating the marker :data:`MARKER` in it with ``O_CREAT | O_EXCL``.  A
recorder that reserved a folder keeps the marker while it records and removes it
with :func:`release` (its files then show the folder is taken).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from app.io.errors import MotionFileError

MARKER = ".xmodal-recording"
_MAX_TRIES = 10_000


def _claim(folder: Path) -> bool:
    """True when this process now owns ``folder`` (new, or empty but for nothing)."""
    try:
        os.mkdir(folder)
    except FileExistsError:
        pass
    try:
        info = os.lstat(folder)
    except FileNotFoundError:
        return False
    if not stat.S_ISDIR(info.st_mode):
        return False  # a file or a symbolic link of that name: never record into (or through) it
    try:
        fd = os.open(folder / MARKER, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except FileExistsError:
        return False  # another recorder holds it
    os.write(fd, f"pid {os.getpid()}\n".encode())
    os.close(fd)
    if any(entry.name != MARKER for entry in os.scandir(folder)):
        os.unlink(folder / MARKER)  # it held a take already
        return False
    return True


def reserve_take_folder(out: str | Path) -> Path:
    """``out``, or the first of ``out-2``, ``out-3``, ... that this process could reserve.

    Raises
    ------
    MotionFileError
        The parent folder cannot be created or written (read-only, full, permissions).
    """
    out = Path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        for number in range(1, _MAX_TRIES):
            candidate = out if number == 1 else out.with_name(f"{out.name}-{number}")
            if _claim(candidate):
                return candidate
    except OSError as exc:
        raise MotionFileError(out, f"the take folder cannot be created ({exc.strerror or exc})") from None
    raise MotionFileError(out, f"{_MAX_TRIES} takes of this name exist; choose another --out")


def release(folder: str | Path) -> None:
    """Remove the reservation marker (the take's own files now hold the folder)."""
    try:
        os.unlink(Path(folder) / MARKER)
    except OSError:
        pass
