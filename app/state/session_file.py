"""Session files (``*.xmodal.json``): what is open, the overlay's offset, and the view state.

Plain JSON so it can be read and diffed by hand::

    {"format": "xmodal-session", "version": 1,
     "primary": "/data/take.c3d", "measured": "/data/xsens", "offset_s": 0.42,
     "frame": 1200, "sensor": "left_lower_arm", "selection": "LWRA",
     "options": {"labels": true, ...}, "camera": {"position": [...], "focal_point": [...], "up": [...]}}

Paths are stored absolute; a file that has moved since gives the usual
"no such file" dialog when the session is opened.
"""

from __future__ import annotations

import json
from pathlib import Path

from app.io.errors import MotionFileError, check_regular_file
from app.state.options import DEFAULT_OPTIONS
from app.state.session_values import MAX_SESSION_BYTES, check_session_values

FORMAT = "xmodal-session"
VERSION = 1
SUFFIX = ".xmodal.json"


def session_state(session, measured_path: str | None, camera: dict | None) -> dict:
    """The JSON-ready state of ``session`` (raises ValueError when nothing is open).

    ``session`` is anything with the attributes of :class:`app.ui.session.Session`: ``document``,
    ``overlay``, ``offset``, ``frame``, ``sensor``, ``selection`` and ``options``.
    """
    if session.document is None:
        raise ValueError("nothing is open, so there is no session to save")
    return {"format": FORMAT, "version": VERSION,
            "primary": str(Path(session.document.path).resolve()),
            "measured": str(Path(measured_path).resolve()) if measured_path and session.overlay else None,
            "offset_s": session.offset if session.overlay else None,
            "frame": session.frame, "sensor": session.sensor, "selection": session.selection,
            "options": dict(session.options), "camera": camera}


def write_session_file(path: str | Path, state: dict) -> Path:
    """Write ``state`` to ``path`` (atomically: a unique temporary file, fsync, rename, fsync of the folder)."""
    path = Path(path)
    from app.io.atomic import write_text_atomic
    return write_text_atomic(path, json.dumps(state, indent=2))


def read_session_file(path: str | Path) -> dict:
    """Read and check a session file.

    Raises
    ------
    ValueError
        Naming the file and what is wrong with it.
    """
    path = Path(path)
    try:
        size = check_regular_file(path, "a session file")  # a FIFO would block the window
        if size > MAX_SESSION_BYTES:
            raise ValueError(f"{path}: not a session file ({size} bytes; a session file is a few hundred)")
        state = json.loads(path.read_text(encoding="utf-8"))
    except MotionFileError as exc:
        raise ValueError(str(exc)) from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the session file ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a session file (invalid JSON: {exc})") from None
    except RecursionError:
        raise ValueError(f"{path}: not a session file (JSON nested too deeply)") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ValueError(f"{path}: not an xmodal session file (no \"format\": \"{FORMAT}\")")
    if state.get("version") != VERSION:
        raise ValueError(f"{path}: session file version {state.get('version')!r}; this xmodal reads {VERSION}")
    if not isinstance(state.get("primary"), str):
        raise ValueError(f"{path}: the session names no file to open (\"primary\")")
    options = state.get("options") or {}
    state["options"] = {k: v for k, v in options.items() if k in DEFAULT_OPTIONS} if isinstance(options, dict) else {}
    for key, kind in (("frame", int), ("sensor", str), ("selection", str)):
        if key in state and not isinstance(state[key], kind):
            raise ValueError(f"{path}: \"{key}\" must be a {kind.__name__}")
    check_session_values(path, state)
    return state
