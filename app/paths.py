"""Where the project's data files and per-user caches live.

The data files (marker sets, sensor placements, device mappings, icons) are the
package ``app.resources``: an installed xmodal (wheel, editable install, the
frozen build) holds them there, mapped from the top-level ``resources/`` folder
of the source tree (setup.py), and :mod:`importlib.resources` finds them.  A
source checkout run without installing (``python -m app`` from its root) has no
``app.resources`` package; there the folder beside ``app/`` is used.
``$XMODAL_RESOURCES`` overrides both (a folder laid out like ``resources/``).
"""

from __future__ import annotations

import os
import sys
from importlib import resources as _importlib_resources
from pathlib import Path

PACKAGE = "app.resources"


def resources_dir() -> Path:
    """The folder of the data files: ``$XMODAL_RESOURCES``, the installed package
    ``app.resources``, or ``resources/`` beside ``app/`` in a source checkout."""
    if "XMODAL_RESOURCES" in os.environ:
        return Path(os.environ["XMODAL_RESOURCES"])
    try:
        root = _importlib_resources.files(PACKAGE)
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "resources"
    # xmodal is never imported from a zip, so the package is a folder on disk; callers open its files by path
    # (numpy, ezc3d and the TOML readers take paths, and messages name them).
    return Path(str(root))


def resource(*parts: str) -> Path:
    """Path of a file under the resources folder; raises FileNotFoundError naming it."""
    path = resources_dir().joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(f"xmodal resource missing: {path}")
    return path


def cache_root() -> Path:
    """Per-user cache folder (not created): ``$XMODAL_CACHE``, else ``$XDG_CACHE_HOME/xmodal``
    (``~/.cache/xmodal``) on Linux, ``%LOCALAPPDATA%\\xmodal\\Cache`` on Windows,
    ``~/Library/Caches/xmodal`` on macOS."""
    if "XMODAL_CACHE" in os.environ:
        return Path(os.environ["XMODAL_CACHE"])
    if "XDG_CACHE_HOME" in os.environ:
        return Path(os.environ["XDG_CACHE_HOME"]) / "xmodal"
    if sys.platform == "win32" and "LOCALAPPDATA" in os.environ:
        return Path(os.environ["LOCALAPPDATA"]) / "xmodal" / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "xmodal"
    return Path.home() / ".cache" / "xmodal"


def cache_dir() -> Path:
    """:func:`cache_root`, created if missing (demo data, numba cache)."""
    root = cache_root()
    root.mkdir(parents=True, exist_ok=True)
    return root
