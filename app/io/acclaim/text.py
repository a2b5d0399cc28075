"""Line-level reading shared by the ASF and AMC parsers.

Acclaim files are plain text in Latin-1 (HDM05 headers contain ``ü``), made of
``:keyword`` sections.  :class:`AcclaimText` keeps every line's number so that
errors can point the user at the exact place in the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from app.io.errors import MotionFileError, check_regular_file, short_quote

# No angle (degrees) or length (ASF units) in a motion file comes near this; beyond it, trigonometry and
# products lose all precision or overflow, so such a value is damage.
MAX_VALUE = 1e9


@dataclass(frozen=True)
class Line:
    """One non-empty, comment-free line: its 1-based ``number`` and ``tokens``."""

    number: int
    tokens: tuple[str, ...]


def read_latin1(path: str | Path, kind: str) -> str:
    """Whole file as text; MotionFileError when it is missing or unreadable."""
    path = Path(path)
    check_regular_file(path, f"a {kind} file")
    try:
        return path.read_bytes().decode("latin-1")
    except FileNotFoundError:
        raise MotionFileError(path, f"{kind} file does not exist") from None
    except IsADirectoryError:
        raise MotionFileError(path, f"expected a {kind} file but this is a folder") from None
    except OSError as exc:
        raise MotionFileError(path, f"cannot read the {kind} file ({exc.strerror})") from None


class AcclaimText:
    """Tokenised lines of an Acclaim file, with helpers that fail by line number."""

    def __init__(self, path: str | Path, text: str):
        self.path = Path(path)
        self.lines: list[Line] = []
        for number, raw in enumerate(text.splitlines(), start=1):
            content = raw.split("#", 1)[0].split()
            if content:
                self.lines.append(Line(number, tuple(content)))

    @classmethod
    def load(cls, path: str | Path, kind: str) -> "AcclaimText":
        return cls(path, read_latin1(path, kind))

    def fail(self, line: Line, problem: str):
        """Raise MotionFileError naming the file and ``line``."""
        where = f"line {line.number}: " if line.number else ""
        raise MotionFileError(self.path, where + problem)

    def floats(self, line: Line, values, count: int) -> list[float]:
        """Exactly ``count`` numbers from ``values``, or fail naming the line."""
        if len(values) != count:
            self.fail(line, f"expected {count} number{'s' if count != 1 else ''}, found {len(values)}")
        try:
            numbers = [float(v) for v in values]
        except ValueError:
            bad = next(v for v in values if not _is_float(v))
            self.fail(line, f"{short_quote(bad)} is not a number")
        for v, number in zip(values, numbers):
            if not abs(number) <= MAX_VALUE:  # also catches nan
                self.fail(line, f"{short_quote(v)} is not a usable value (not finite, or beyond {MAX_VALUE:g})")
        return numbers

    def sections(self) -> dict[str, list[Line]]:
        """``{":keyword": lines}``; words after the keyword on its own line
        form the first entry."""
        out: dict[str, list[Line]] = {}
        current = None
        for line in self.lines:
            head = line.tokens[0]
            if head.startswith(":"):
                current = out.setdefault(head.lower(), [])
                if len(line.tokens) > 1:
                    current.append(Line(line.number, line.tokens[1:]))
            elif current is not None:
                current.append(line)
        return out


def _is_float(value: str) -> bool:
    try:
        float(value)
    except ValueError:
        return False
    return True
