"""Output names from tokens a file or a user chose, and writes that stay in the output folder.

A sensor label, a device id or a stem comes from outside (an MVNX ``label``, a
mapping TOML, ``--stem``); put unchecked into a file name it can hold ``/``,
``..`` or a newline and send a write anywhere.  Every output name is therefore
built from :func:`safe_token` pieces (letters, digits, ``_ . -``; no ``..``; at
most :data:`MAX_TOKEN` characters), a stem the user typed is refused by
:func:`check_stem` if it is not one already, and :func:`inside` resolves the
final path and refuses it unless it lies in the output folder (symbolic links
included) -- the last guard, whatever a name-builder forgot.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from app.io.errors import MotionFileError, short_quote

MAX_TOKEN = 64  # characters of one name piece: stem + place + id + suffix stay far below NAME_MAX (255)
MAX_STEM = 100
_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def safe_token(text: object, *, fallback: str = "sensor", limit: int = MAX_TOKEN) -> str:
    """``text`` as one file-name piece: runs of other characters become ``-``, ``..`` becomes ``.``,
    no leading or trailing ``-``/``.``, at most ``limit`` characters; ``fallback`` when nothing is left.

    >>> safe_token("p/../../elsewhere/ESCAPED")
    'p-.-.-elsewhere-ESCAPED'
    """
    token = _UNSAFE.sub("-", str(text))
    while ".." in token:
        token = token.replace("..", ".")
    token = token[:limit].strip("-.")
    return token or fallback


def has_control(text: str) -> bool:
    """True when ``text`` holds a control character (a newline, a tab, NUL...)."""
    return bool(_CONTROL.search(text))


def check_stem(stem: str, source: str = "--stem") -> str:
    """``stem`` if it is a plain name piece; :class:`MotionFileError` naming ``source`` when it holds
    a separator, ``..``, a control character, is absolute or longer than :data:`MAX_STEM`."""
    text = str(stem)
    if not text.strip():
        raise MotionFileError(source, "is empty; give the start of the file names")
    if has_control(text):
        raise MotionFileError(source, f"{short_quote(text)} holds a control character (a newline?)")
    if "/" in text or "\\" in text or os.path.isabs(text) or (os.altsep and os.altsep in text):
        raise MotionFileError(source, f"{short_quote(text)} is a path; give only the start of the file names "
                                      "(the folder is --out)")
    if ".." in text:
        raise MotionFileError(source, f"{short_quote(text)} holds '..'; give a plain name")
    if len(text) > MAX_STEM:
        raise MotionFileError(source, f"is {len(text)} characters long; at most {MAX_STEM}")
    return text


def stem_of(path: str | Path) -> str:
    """A safe stem from an input file's name (its stem, sanitised and bounded)."""
    return safe_token(Path(path).stem, fallback="export", limit=MAX_STEM)


def inside(folder: str | Path, name: str) -> Path:
    """``folder / name``, refused (:class:`MotionFileError`) unless ``name`` is one plain component and
    the resolved result lies inside the resolved ``folder``."""
    folder = Path(folder)
    if not name or name in (".", "..") or "/" in name or "\\" in name or has_control(name):
        raise MotionFileError(folder, f"refusing to write {short_quote(name)}: not a plain file name")
    target = folder / name
    base = folder.resolve()
    if not target.resolve().is_relative_to(base) or target.resolve().parent != base:
        raise MotionFileError(folder, f"refusing to write {short_quote(name)}: it would land outside the folder")
    return target


def clean_text(text: object) -> str:
    """``text`` with control characters replaced by spaces (for one-line header fields)."""
    return _CONTROL.sub(" ", str(text))


MAX_NAME = 64  # characters of a sensor label or body place a file states


def check_sensor_names(path: str | Path, names: list, field: str, *, unique: bool = True) -> list[str]:
    """``names`` (sensor labels or places read from ``path``) if each is a non-empty text of at most
    :data:`MAX_NAME` characters without control characters and none repeats; else
    :class:`MotionFileError` naming ``path``, ``field`` and the first bad name (quoted short)."""
    seen = set()
    for k, name in enumerate(names):
        if not isinstance(name, str) or not name.strip():
            raise MotionFileError(path, f"{field} {k + 1} has no name (missing or empty)")
        if has_control(name):
            raise MotionFileError(path, f"{field} {short_quote(name)} holds a control character (a newline?)")
        if len(name) > MAX_NAME:
            raise MotionFileError(path, f"{field} {short_quote(name)} is longer than {MAX_NAME} characters")
        if unique and name in seen:
            raise MotionFileError(path, f"{field} {short_quote(name)} appears twice; each sensor needs its own")
        seen.add(name)
    return list(names)
