"""A take folder reserved atomically, so two recorders started together never share one.

Looking for a free name and then creating files in it is a race: a second
``xmodal record --out race`` started while the first is still opening its port
finds ``race`` empty, takes it too and truncates the first one's exports.  The
reservation is therefore made by the file system, which lets only one process
succeed: :func:`os.mkdir` of a new folder, or, for an empty folder that exists
already, linking the marker :data:`MARKER` into it (``link`` fails if the name
exists).  A recorder that reserved a folder keeps the marker while it records and
removes it with :func:`release` (its files then show the folder is taken).

The marker is locked (:func:`app.io.lock_files.try_lock`) before it is linked in,
and the lock is held while the recorder records.  The kernel drops that lock when
its holder dies in any way, ``kill -9`` included, so a marker left behind by a dead
recorder is told apart from a live one: a stale marker in a folder that holds the
dead recorder's files is removed (the files keep the folder taken), and a folder
holding nothing but a stale marker is reserved again.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from app.io.errors import MotionFileError
from app.io.lock_files import try_lock

MARKER = ".xmodal-recording"
_MAX_TRIES = 10_000
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_held: dict[Path, int] = {}  # reserved folder -> the locked marker's descriptor (closing it drops the lock)


def _locked_marker(folder: Path) -> int | None:
    """A descriptor of a new, locked marker in ``folder``; None when a marker is there already."""
    temporary = folder / f"{MARKER}.{os.getpid()}"
    fd = os.open(temporary, os.O_RDWR | os.O_CREAT | os.O_TRUNC | _NOFOLLOW, 0o644)
    try:
        try_lock(fd)  # nobody else knows this name yet: the lock is free
        os.write(fd, f"pid {os.getpid()}\n".encode())
        os.link(temporary, folder / MARKER)  # it appears already locked: never mistaken for a dead one's
        return fd
    except FileExistsError:
        os.close(fd)
        return None
    except OSError as exc:
        os.close(fd)
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK):
            raise
        return _exclusive_marker(folder)  # a file system without hard links
    finally:
        os.unlink(temporary)


def _exclusive_marker(folder: Path) -> int | None:
    """The marker created ``O_EXCL``, then locked (a short window in which it looks stale)."""
    try:
        fd = os.open(folder / MARKER, os.O_RDWR | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o644)
    except FileExistsError:
        return None
    try_lock(fd)
    os.write(fd, f"pid {os.getpid()}\n".encode())
    return fd


def _stale_marker(folder: Path) -> int | None:
    """The locked descriptor of ``folder``'s marker when its owner is dead (None: alive, or gone)."""
    try:
        fd = os.open(folder / MARKER, os.O_RDWR | _NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None  # released meanwhile, or not a plain file: leave the folder alone
    if stat.S_ISREG(os.fstat(fd).st_mode) and try_lock(fd):
        try:
            if os.stat(folder / MARKER, follow_symlinks=False).st_ino == os.fstat(fd).st_ino:
                return fd  # still the marker in the folder, and nobody holds it
        except OSError:
            pass
    os.close(fd)
    return None


def _holds_a_take(folder: Path) -> bool:
    with os.scandir(folder) as entries:
        return any(not entry.name.startswith(MARKER) for entry in entries)


def _claim(folder: Path) -> bool:
    """True when this process now owns ``folder`` (new, or empty)."""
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
    fd = _locked_marker(folder)
    if fd is None:
        fd = _stale_marker(folder)  # another recorder's marker: alive, or dead (killed) and left behind
        if fd is None:
            return False
        if _holds_a_take(folder):
            os.unlink(folder / MARKER)  # the dead recorder's files keep its take; its marker goes
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()}\n".encode())
    if _holds_a_take(folder):
        os.unlink(folder / MARKER)  # it held a take already
        os.close(fd)
        return False
    _held[folder] = fd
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
    """Remove the reservation marker (the take's own files now hold the folder), then drop its lock.

    In this order: a lock dropped first would let another recorder take the folder over as stale
    and this unlink remove that recorder's marker."""
    folder = Path(folder)
    fd = _held.pop(folder, None)
    try:
        os.unlink(folder / MARKER)
    except OSError:  # Windows removes no file that is open: close it first there
        if fd is not None:
            os.close(fd)
            fd = None
        try:
            os.unlink(folder / MARKER)
        except OSError:
            pass
    if fd is not None:
        os.close(fd)
