"""What persists between runs (QSettings, INI format in the user's config folder):
window geometry and dock layout, recent files, view options, last folder.  The body places of
each set of devices are :mod:`app.state.device_places` (one key for capture and calibration)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QSettings

if TYPE_CHECKING:  # the session pulls in scipy; the start-up window reads its settings before that loads
    from app.ui.session import Session

MAX_RECENT = 10


def app_settings() -> QSettings:
    """The application's settings store (tests redirect it with ``QSettings.setPath``)."""
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, "xmodal", "xmodal")


def recent_files(settings: QSettings) -> list[str]:
    """Recently opened paths, newest first (only those that still exist)."""
    raw = settings.value("recent/files", "[]")
    try:
        paths = json.loads(raw) if isinstance(raw, str) else []
    except json.JSONDecodeError:  # a hand-edited or foreign value: start afresh rather than fail
        paths = []
    return [p for p in paths if isinstance(p, str) and Path(p).exists()][:MAX_RECENT]


def add_recent(settings: QSettings, path: str | Path) -> list[str]:
    """Put ``path`` first in the recent files and return the new list."""
    path = str(Path(path).resolve())
    paths = [path] + [p for p in recent_files(settings) if p != path]
    settings.setValue("recent/files", json.dumps(paths[:MAX_RECENT]))
    return paths[:MAX_RECENT]


def save_options(settings: QSettings, session: Session) -> None:
    settings.setValue("view/options", json.dumps(session.options))


def restore_options(settings: QSettings, session: Session) -> None:
    """Apply the saved view options; unknown or malformed entries are ignored."""
    from app.ui.session import DEFAULT_OPTIONS
    raw = settings.value("view/options", "{}")
    try:
        saved = json.loads(raw) if isinstance(raw, str) else {}
    except json.JSONDecodeError:
        return
    for name, value in saved.items() if isinstance(saved, dict) else ():
        if name in DEFAULT_OPTIONS and isinstance(value, (bool, int, float)):
            session.set_option(name, value)


def last_folder(settings: QSettings) -> str:
    return str(settings.value("files/last_folder", str(Path.home())))


def set_last_folder(settings: QSettings, path: str | Path) -> None:
    path = Path(path)
    settings.setValue("files/last_folder", str(path if path.is_dir() else path.parent))
