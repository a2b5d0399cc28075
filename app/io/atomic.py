"""Write a file so that a reader sees the old content or the new one, never half of either.

:func:`atomic_write` opens a temporary file with a unique name in the target's
folder (the same file system, so the rename is atomic), hands it to the
caller, then flushes and ``fsync``s it, renames it over the target with
:func:`os.replace` and ``fsync``s the folder, so that the rename itself
survives a power cut.  A failure anywhere removes the temporary file and
leaves the target as it was.

The standard library has the pieces (:func:`tempfile.mkstemp`, :func:`os.replace`)
but nothing that does all of it, hence this module.  The temporary file's
mode is set to what a plain ``open(path, "w")`` would give (``0o666`` less the
umask), because ``mkstemp``'s private ``0o600`` would otherwise stick to the result.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def fsync_folder(folder: str | Path) -> None:
    """``fsync`` a folder so that renames and new names in it are on disk (a no-op where folders
    cannot be opened, e.g. on Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on folders; the rename is still atomic
    finally:
        os.close(fd)


def temporary_path(path: str | Path, suffix: str = ".part") -> Path:
    """A new, unique, empty file beside ``path`` whose name ends in ``suffix`` (for writers that
    need a name, not a handle, e.g. numpy or ezc3d); the caller renames it with :func:`commit`
    or removes it."""
    path = Path(path)
    # the prefix is bounded: a target name near NAME_MAX (255) must not give a temporary name beyond it
    fd, name = tempfile.mkstemp(prefix=f".{path.name[:100]}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    os.chmod(name, 0o666 & ~_umask())
    return Path(name)


def commit(temporary: str | Path, path: str | Path) -> Path:
    """``fsync`` ``temporary``, rename it to ``path`` and ``fsync`` the folder."""
    fd = os.open(temporary, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(temporary, path)
    fsync_folder(Path(path).parent)
    return Path(path)


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", *, encoding: str | None = "utf-8",
                 newline: str | None = None) -> Iterator[IO]:
    """Context manager: a file handle whose content replaces ``path`` when the block ends normally.

    Parameters
    ----------
    path : str or Path
        The target; its folder must exist.
    mode : {"w", "wb"}
    encoding, newline
        As for :func:`open` (ignored in binary mode).

    Examples
    --------
    >>> with atomic_write(out, newline="") as handle:   # doctest: +SKIP
    ...     handle.write("time,x\\n")
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write writes whole files: mode must be 'w' or 'wb', not {mode!r}")
    path = Path(path)
    tmp = temporary_path(path)
    try:
        binary = mode == "wb"
        with open(tmp, mode, encoding=None if binary else encoding, newline=None if binary else newline) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    fsync_folder(path.parent)


def write_text_atomic(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_write`; returns ``path``."""
    with atomic_write(path, encoding=encoding, newline="") as handle:
        handle.write(text)
    return Path(path)


def write_npz_atomic(path: str | Path, arrays: dict, *, compressed: bool = False) -> Path:
    """Write ``arrays`` (name -> array) as a NumPy ``.npz`` archive replacing ``path`` atomically.

    Written through a file handle, so numpy does not append ``.npz`` to the temporary name.
    """
    import numpy as np  # the one writer here that needs it; the text writers stay numpy-free

    with atomic_write(path, "wb") as handle:
        (np.savez_compressed if compressed else np.savez)(handle, **arrays)
    return Path(path)
