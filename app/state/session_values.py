"""The values of a session file (``*.xmodal.json``) checked before the window uses any of them.

A session file comes from anywhere; before these checks a FIFO in its place blocked the
window, JSON nested 200,000 deep or ``"measured": 5`` or ``"speed": NaN`` hung or crashed it, a
camera ``up`` of ``[0, 0, 0]``, ``"offset_s": "abc"`` or ``"speed": [1]`` gave tracebacks and an
``offset_s`` of 1e308 a RuntimeWarning.  Every refusal is a ``ValueError`` naming the file and the
key, which the window shows as one line.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path

MAX_OFFSET_S = 24 * 3600.0  # the overlay's shift against the primary: a day is beyond any take
MAX_SESSION_BYTES = 1 << 20  # a session file is a few hundred bytes; a megabyte is not one
MAX_COORDINATE = 1e7  # camera coordinates, in the scene's units (mm at most): 10 km


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _vector(path: Path, key: str, value) -> list[float]:
    if not isinstance(value, list) or len(value) != 3 or not all(_real(v) and abs(v) <= MAX_COORDINATE for v in value):
        raise ValueError(f"{path}: \"camera\" {key} must be three finite numbers")
    return [float(v) for v in value]


def check_session_values(path: Path, state: dict) -> None:
    """Raise ``ValueError`` naming ``path`` and the key of the first value of a wrong type or range."""
    if state.get("measured") is not None and not isinstance(state["measured"], str):
        raise ValueError(f"{path}: \"measured\" must be a file name or null")
    offset = state.get("offset_s")
    if offset is not None and not (_real(offset) and abs(offset) <= MAX_OFFSET_S):
        raise ValueError(f"{path}: \"offset_s\" must be a number of seconds within ±{MAX_OFFSET_S:g}")
    frame = state.get("frame")
    if frame is not None and not (isinstance(frame, int) and not isinstance(frame, bool) and 0 <= frame < 2**31):
        raise ValueError(f"{path}: \"frame\" must be a whole number from 0")
    options = state.get("options", {})
    if "speed" in options and not _real(options["speed"]):
        raise ValueError(f"{path}: \"options\" speed must be a finite number")
    for name, value in options.items():
        if name != "speed" and not isinstance(value, bool):
            raise ValueError(f"{path}: \"options\" {name} must be true or false")
    camera = state.get("camera")
    if camera is None:
        return
    if not isinstance(camera, dict):
        raise ValueError(f"{path}: \"camera\" must be an object with position, focal_point and up")
    vectors = {key: _vector(path, key, camera[key]) for key in ("position", "focal_point", "up") if key in camera}
    if "up" in vectors and not any(vectors["up"]):
        raise ValueError(f"{path}: \"camera\" up is the zero vector; it gives no direction")
    if "position" in vectors and vectors.get("position") == vectors.get("focal_point"):
        raise ValueError(f"{path}: \"camera\" position and focal_point are the same point")
