"""Low-level parsing shared by the Xsens text readers.

MT Manager text exports and Xsens DOT CSV files are both "a few header lines,
one line of column names, then one line of numbers per sample".  This module
turns such a file into a :class:`TextTable` (header facts, column names, a
float matrix with NaN for empty or ``NaN`` cells) and provides the sample
counter handling every Xsens reader needs: unwrapping the 16-bit counter and
placing samples on a uniform grid so dropped samples become NaN rows.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.io.errors import MotionFileError, check_regular_file, short_quote

COUNTER_MODULUS = 65536  # Xsens PacketCounter / Counter are 16-bit and wrap
MAX_MISSING_PER_SAMPLE = 16  # more missing samples per sample present than this is a damaged counter
_RATE_PATTERN = re.compile(r"([0-9]+(?:\.[0-9]*)?)\s*Hz", re.IGNORECASE)
_MISSING = {"", "nan", "-nan", "n/a", "na"}


@dataclass
class TextTable:
    """The numeric body of an Xsens text export.

    Parameters
    ----------
    columns : list of str
        Column names as written in the file (trailing empty names removed).
    values : (N, C) float
        One row per data line; NaN where a cell is empty or ``NaN``.
    line_numbers : (N,) int
        1-based line number of each row in the file (for error messages).
    truncated_last_line : bool
        True when the final line was cut short (recording stopped mid-write)
        and was dropped.
    """

    columns: list[str]
    values: np.ndarray
    line_numbers: np.ndarray
    truncated_last_line: bool = False
    index: dict[str, int] = field(init=False)

    def __post_init__(self):
        self.index = {name: i for i, name in enumerate(self.columns)}

    def has(self, *names: str) -> bool:
        return all(n in self.index for n in names)

    def column(self, name: str) -> np.ndarray:
        """(N,) float values of column ``name``."""
        return self.values[:, self.index[name]]

    def block(self, names) -> np.ndarray:
        """(N, len(names)) float values of several columns."""
        return self.values[:, [self.index[n] for n in names]]


def read_lines(path: Path) -> list[str]:
    """Lines of a text file without line ends (LF, CRLF or CR).

    UTF-8 (with or without BOM) is tried first; Xsens tools on Windows may
    write Latin-1 comments, which is the fallback.
    """
    check_regular_file(path, "an Xsens text export")
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise MotionFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    if b"\x00" in raw[:4096]:
        raise MotionFileError(path, "is a binary file, not an Xsens text export")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return text.splitlines()


def split_fields(line: str, sep: str) -> list[str]:
    """Cells of one line, stripped; trailing empty cells (MTx exports end every
    line with a tab) are removed."""
    cells = [c.strip() for c in line.split(sep)]
    while cells and cells[-1] == "":
        cells.pop()
    return cells


def parse_table(path: Path, lines: list[str], header_index: int, sep: str) -> TextTable:
    """Parse the column line ``lines[header_index]`` and every data line after it.

    Raises
    ------
    MotionFileError
        If a cell is not a number (naming the line and column), a line has
        more cells than there are columns, or there are no data lines.
    """
    columns = split_fields(lines[header_index], sep)
    n_cols = len(columns)
    rows: list[list[float]] = []
    numbers: list[int] = []
    truncated = False
    data = [(i, line) for i, line in enumerate(lines[header_index + 1:], start=header_index + 2)
            if line.strip()]
    for k, (line_no, line) in enumerate(data):
        cells = line.split(sep)
        # Empty cells are meaningful in the middle (e.g. empty UTC_* columns) but
        # a line may carry extra trailing separators: cut only those.
        while len(cells) > n_cols and cells[-1].strip() == "":
            cells.pop()
        if len(cells) > n_cols:
            raise MotionFileError(path, f"line {line_no} has {len(cells)} values but the column line "
                                        f"names only {n_cols} columns")
        if len(cells) < n_cols:
            if k == len(data) - 1 and k > 0:
                truncated = True  # the recorder stopped mid-line; keep the complete samples
                break
            raise MotionFileError(path, f"line {line_no} has {len(cells)} values, expected {n_cols} "
                                        f"(one per column: {', '.join(columns[:4])}, ...)")
        row = []
        for col, cell in zip(columns, cells):
            cell = cell.strip()
            if cell.lower() in _MISSING:
                row.append(np.nan)
                continue
            try:
                value = float(cell)
            except ValueError:
                raise MotionFileError(path, f"line {line_no}, column {col[:40]}: {short_quote(cell)} "
                                            "is not a number") from None
            if value in (np.inf, -np.inf):
                raise MotionFileError(path, f"line {line_no}, column {col[:40]}: {short_quote(cell)} "
                                            "is not a finite number")
            row.append(value)
        rows.append(row)
        numbers.append(line_no)
    if not rows:
        raise MotionFileError(path, "has a column line but no samples")
    return TextTable(columns, np.array(rows, dtype=float).reshape(len(rows), n_cols),
                     np.array(numbers), truncated)


def rate_from_text(text: str) -> float | None:
    """Rate in Hz from a header value such as ``"100.0Hz"`` or ``"60Hz"``."""
    match = _RATE_PATTERN.search(text)
    return float(match.group(1)) if match else None


def unwrap_counter(path: Path, raw: np.ndarray, line_numbers: np.ndarray,
                   modulus: int | None = COUNTER_MODULUS) -> tuple[np.ndarray, np.ndarray]:
    """Unwrap a wrapping sample counter.

    Parameters
    ----------
    raw : (N,) float
        Counter as read (0 ... modulus-1).
    line_numbers : (N,) int
        File lines of the samples, for error messages.
    modulus : int or None
        Wrap-around value; None for counters that never wrap (MVNX frame index).

    Returns
    -------
    counter : (M,) int64
        Strictly increasing counter starting at ``raw[0]``.
    keep : (N,) bool
        False for repeated samples (same counter as the previous one), which
        are dropped.
    """
    if not np.isfinite(raw).all():
        bad = int(line_numbers[np.flatnonzero(~np.isfinite(raw))[0]])
        raise MotionFileError(path, f"line {bad}: the sample counter is empty")
    top = modulus if modulus is not None else 2**31
    wrong = (raw < 0) | (raw >= top) | (raw != np.floor(raw))
    if wrong.any():
        k = int(np.flatnonzero(wrong)[0])
        raise MotionFileError(path, f"line {int(line_numbers[k])}: the sample counter {raw[k]:.12g} is not a "
                                    f"whole number from 0 to {top - 1}")
    raw = raw.astype(np.int64)
    steps = np.diff(raw)
    if modulus is not None:
        steps = np.mod(steps, modulus)
        # a step of more than half the range is a counter running backwards,
        # not 30000 lost samples
        backwards = steps > modulus // 2
    else:
        backwards = steps < 0
    if backwards.any():
        k = int(np.flatnonzero(backwards)[0])
        raise MotionFileError(path, f"line {int(line_numbers[k + 1])}: the sample counter goes back from "
                                    f"{raw[k]} to {raw[k + 1]}; the samples are out of order")
    keep = np.concatenate([[True], steps != 0])
    counter = raw[0] + np.concatenate([[0], np.cumsum(steps)])
    return counter[keep], keep


def place_on_grid(counter: np.ndarray, values: np.ndarray, path=None) -> tuple[np.ndarray, np.ndarray, int]:
    """Put samples on a uniform counter grid; missing samples become NaN rows.

    Parameters
    ----------
    counter : (N,) int64
        Strictly increasing unwrapped counter.
    values : (N, C) float
    path : path, optional
        The file, named in the :class:`MotionFileError` raised when the counter spans more than
        ``MAX_MISSING_PER_SAMPLE`` missing samples per sample held (ValueError without a path).

    Returns
    -------
    grid_counter : (M,) int64
        ``counter[0] ... counter[-1]`` without holes.
    grid_values : (M, C) float
    dropped : int
        ``M - N``, the number of samples missing by the counter.
    """
    span = int(counter[-1] - counter[0]) + 1
    if span > MAX_MISSING_PER_SAMPLE * len(counter) + COUNTER_MODULUS:
        # memory bounded by the file: each missing sample becomes a row, so a counter that claims
        # millions of lost samples between a few lines is damage, not a recording
        problem = (f"the sample counter spans {span} samples but the file holds {len(counter)}; "
                   "the counter is damaged")
        if path is None:
            raise ValueError(problem)
        raise MotionFileError(path, problem)
    grid = np.arange(counter[0], counter[-1] + 1, dtype=np.int64)
    out = np.full((len(grid), values.shape[1]), np.nan)
    out[counter - counter[0]] = values
    return grid, out, len(grid) - len(counter)
