"""Parsing the numbers of an Acclaim AMC file into per-bone arrays.

An AMC file is a header (``#`` comments, ``:FULLY-SPECIFIED``, ``:DEGREES``)
followed by frames: a line with the frame number, then one line per bone,
``name v1 v2 ...`` with one value per dof of that bone in the ASF.

Parsing is in two passes for speed.  :func:`_parse_regular` handles the usual
case (every frame lists the same bones in the same order) with one
``str.split`` and one numpy string-to-float conversion for the whole file.  If
the file is anything else, :func:`_parse_lines` reads it line by line, which
accepts irregular frames and finds the exact line of any error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.skeleton import Skeleton
from app.io.acclaim.text import MAX_VALUE, AcclaimText, Line
from app.io.errors import MotionFileError, short_quote

MAX_FRAME = 2**31 - 1  # frame numbers are stored as int32 downstream (first_frame)
_FRAME_LINE = re.compile(r"^[ \t]*\d+[ \t]*\r?$", re.M)


@dataclass(frozen=True)
class AmcValues:
    """Raw AMC contents.

    ``values[b]`` is (T, len(skeleton.dofs[b])) in file units (angles in the
    file's angle unit, root translation in ASF length units), zero for bones
    the file does not list.
    """

    flags: tuple[str, ...]
    first_frame: int
    values: list[np.ndarray]

    @property
    def n_frames(self) -> int:
        return self.values[0].shape[0]


def parse_amc(path: str | Path, text: str, skeleton: Skeleton) -> AmcValues:
    """Read every frame of AMC ``text`` (the contents of ``path``) for ``skeleton``."""
    match = _FRAME_LINE.search(text)
    header = text[:match.start()] if match else text
    flags = _header_flags(path, header)
    if match is None:
        raise MotionFileError(path, "AMC file has no frames (no line with a frame number)")
    first_line = header.count("\n") + 1
    regular = _parse_regular(text[match.start():], skeleton)
    if regular is not None:
        first_frame, values = regular
    else:
        first_frame, values = _parse_lines(AcclaimText(path, text), first_line, skeleton,
                                           ":FULLY-SPECIFIED" in flags)
    return AmcValues(flags=flags, first_frame=first_frame, values=values)


def _header_flags(path, header: str) -> tuple[str, ...]:
    flags = []
    for number, raw in enumerate(header.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if not line.startswith(":"):
            raise MotionFileError(path, f"line {number}: {line.split()[0]!r} comes before the first "
                                        "frame number; this does not look like an AMC file")
        flags.append(line.split()[0].upper())
    return tuple(flags)


def _parse_regular(body: str, skeleton: Skeleton):
    """Fast path: ``(first_frame, values)`` or None when the file is not regular."""
    lines = body.split("\n", 2 + 2 * skeleton.n_bones)[1:]
    template = []  # (bone index, value count) of the first frame, in file order
    for line in lines:
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0].isdigit() and len(tokens) == 1:
            break
        if tokens[0] not in skeleton.names or "#" in line:
            return None
        template.append((skeleton.index(tokens[0]), len(tokens) - 1))
    else:
        if len(lines) > 1 + 2 * skeleton.n_bones:
            return None  # the first frame lists more lines than the skeleton has bones
    bones = [b for b, _ in template]
    if not template or len(set(bones)) != len(bones) or "#" in body:
        return None
    if any(n != len(skeleton.dofs[b]) for b, n in template):
        return None
    tokens = body.split()
    width = 1 + sum(1 + n for _, n in template)
    if len(tokens) % width:
        return None
    n_frames = len(tokens) // width
    offset = 1
    for b, n in template:
        if tokens[offset::width] != [skeleton.names[b]] * n_frames:
            return None
        offset += 1 + n
    try:
        # Column by column: a strided slice of the token list is a C-speed copy,
        # and map(float) beats numpy's string-to-float cast.
        frames = np.fromiter(map(int, tokens[0::width]), np.int64, n_frames)
        values = [np.zeros((n_frames, len(d))) for d in skeleton.dofs]
        offset = 1
        for b, n in template:
            for k in range(n):
                values[b][:, k] = np.fromiter(map(float, tokens[offset + 1 + k::width]), float, n_frames)
            offset += 1 + n
    except (ValueError, OverflowError):
        return None
    if not all(np.all(np.abs(v) <= MAX_VALUE) for v in values):
        return None  # the slow path names the line of the nan, inf or absurd value
    if frames[0] > MAX_FRAME or not np.array_equal(frames, frames[0] + np.arange(n_frames)):
        return None
    return int(frames[0]), values


def _parse_lines(text: AcclaimText, first_line: int, skeleton: Skeleton, fully_specified: bool):
    """Slow path: line by line, raising MotionFileError at the first bad line."""
    last = text.lines[-1].number
    frames: list[tuple[int, Line, dict[int, list[float]]]] = []
    for line in text.lines:
        if line.number < first_line or line.tokens[0].startswith(":"):
            continue
        if len(line.tokens) == 1 and line.tokens[0].isdigit():
            number = int(line.tokens[0]) if len(line.tokens[0]) <= 12 else MAX_FRAME + 1
            if number > MAX_FRAME:
                text.fail(line, f"frame number {short_quote(line.tokens[0])} is beyond {MAX_FRAME}")
            if frames and number != frames[-1][0] + 1:
                text.fail(line, f"frame {number} follows frame {frames[-1][0]}; frame numbers "
                                "must count up by one")
            frames.append((number, line, {}))
            continue
        hint = " (the file may be truncated)" if line.number == last else ""
        name, *values = line.tokens
        if name not in skeleton.names:
            text.fail(line, f"unknown bone {name!r}: the skeleton {Path(skeleton.provenance.source).name} "
                            f"has no such bone{hint}")
        b = skeleton.index(name)
        dofs = skeleton.dofs[b]
        if len(values) != len(dofs):
            text.fail(line, f"bone {name!r} has {len(dofs)} dofs ({' '.join(dofs) or 'none'}) in the "
                            f"skeleton but {len(values)} values here{hint}")
        frame_values = frames[-1][2]
        if b in frame_values:
            text.fail(line, f"bone {name!r} appears twice in frame {frames[-1][0]}")
        frame_values[b] = text.floats(line, values, len(dofs))
    _check_complete(text, frames, fully_specified)
    values = [np.zeros((len(frames), len(d))) for d in skeleton.dofs]
    for t, (_, _, frame_values) in enumerate(frames):
        for b, row in frame_values.items():
            values[b][t] = row
    return frames[0][0], values


def _check_complete(text: AcclaimText, frames, fully_specified: bool) -> None:
    """A fully specified file lists the first frame's bones in every frame, so
    a frame with fewer bones means the file was cut short."""
    if not fully_specified or not frames:
        return
    expected = set(frames[0][2])
    for number, line, frame_values in frames:
        missing = expected - set(frame_values)
        if missing:
            text.fail(line, f"frame {number} has no values for {len(missing)} of its bones "
                            f"(the file may be truncated)")
