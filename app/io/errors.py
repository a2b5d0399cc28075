"""Errors that reach the user: they name the file (or port) and the problem."""

from __future__ import annotations

from pathlib import Path


class MotionFileError(Exception):
    """A file could not be read as motion data.

    Parameters
    ----------
    path : str or Path
        The file the user asked for.
    problem : str
        What is wrong, in words a user can act on.
    """

    def __init__(self, path: str | Path, problem: str):
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML file ``path``; :class:`MotionFileError` saying ``what`` it is when it cannot be
    read or is not valid TOML (e.g. ``what="the placement file"``)."""
    import tomllib

    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise MotionFileError(path, f"{what} cannot be read ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MotionFileError(path, f"{what} is not valid TOML: {exc}") from None
