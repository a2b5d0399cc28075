"""The sentence a user sees when a file load or a task fails (names the file, never a traceback)."""

from __future__ import annotations

from pathlib import Path

from app.io.errors import MotionFileError


def describe_failure(path: str | Path, exc: BaseException) -> str:
    """A user-facing sentence for a failed open or task; names the file (or what the task worked on)."""
    if isinstance(exc, MotionFileError):
        return str(exc)
    if isinstance(exc, (OSError, ValueError, KeyError)):
        detail = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        return f"{path}: {detail}"
    return f"{path}: unexpected error while reading ({type(exc).__name__}: {exc})"
