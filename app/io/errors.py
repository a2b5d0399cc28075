"""Errors that reach the user: they name the file (or port) and the problem."""

from __future__ import annotations

import re
import stat
from pathlib import Path

MAX_MESSAGE = 300  # characters of "xmodal: error: path: problem", the most a user should have to read
_PREFIX = len("xmodal: error: ")
MAX_QUOTE = 40  # characters of a quoted bad token
# a quoted token opens after a non-word character and closes before one (so the text between the
# closing quote of one token and the opening quote of the next is never taken for a token)
_QUOTED = re.compile(r"(?<!\w)'([^'\n]{%d,})'(?!\w)" % (MAX_QUOTE + 1))


def short_quote(token: object) -> str:
    """``repr`` of a token from a file, cut to :data:`MAX_QUOTE` characters (a damaged file can hold a
    "number" megabytes long)."""
    text = repr(str(token))
    return text if len(text) <= MAX_QUOTE else text[:MAX_QUOTE - 4] + "...'"


MAX_PATH_SHOWN = 120  # characters of a path in a message: its start and its end (the file's name)
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def short_path(path: str) -> str:
    """``path`` for a one-line message: control characters (a newline in a name) as ``?``, and a path
    longer than :data:`MAX_PATH_SHOWN` cut in the middle (the file's name at the end stays)."""
    text = _CONTROL.sub("?", str(path))
    if len(text) <= MAX_PATH_SHOWN:
        return text
    return text[:30] + "..." + text[-(MAX_PATH_SHOWN - 33):]


def _shorten(path: str, problem: str) -> str:
    """The problem with long quoted tokens cut and the whole message kept within MAX_MESSAGE."""
    problem = " ".join(problem.split())  # one line, whatever a library put in its message
    problem = _QUOTED.sub(lambda m: short_quote(m.group(1)), problem)
    room = max(MAX_MESSAGE - _PREFIX - len(path) - 2, 60)
    return problem if len(problem) <= room else problem[:room - 3] + "..."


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
        shown = short_path(self.path)
        self.problem = _shorten(shown, str(problem))
        super().__init__(f"{shown}: {self.problem}")


def check_regular_file(path: str | Path, what: str = "the file") -> int:
    """The size in bytes of ``path``; :class:`MotionFileError` when it is missing, a folder, or not a
    regular file (a FIFO or device would block or never end, so it is refused before it is opened)."""
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise MotionFileError(path, f"{what} does not exist") from None
    except OSError as exc:
        raise MotionFileError(path, f"{what} cannot be read ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise MotionFileError(path, f"expected {what} but this is a folder")
    if not stat.S_ISREG(info.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device or socket"
        raise MotionFileError(path, f"expected {what} but this is {kind}, not a regular file")
    return info.st_size


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML file ``path``; :class:`MotionFileError` saying ``what`` it is when it cannot be
    read or is not valid TOML (e.g. ``what="the placement file"``)."""
    import tomllib

    path = Path(path)
    check_regular_file(path, what)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise MotionFileError(path, f"{what} cannot be read ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MotionFileError(path, f"{what} is not valid TOML: {exc}") from None
    except (RecursionError, MemoryError):  # arrays or tables nested thousands deep
        raise MotionFileError(path, f"{what} nests arrays or tables too deeply to be a settings file") from None
