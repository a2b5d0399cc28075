"""The installed distribution holds every data file: each file under resources/ matches a package-data
pattern of app.resources (pyproject.toml), so a new kind of resource cannot be left out of the wheel."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import app

REPO = Path(app.__file__).resolve().parent.parent


def test_every_resource_file_is_package_data():
    patterns = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    mine = patterns["app.resources"]
    files = [p.relative_to(REPO / "resources").as_posix() for p in (REPO / "resources").rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.name != "__init__.py"]
    assert len(files) > 10, "the walk found too few files"
    missing = [f for f in files if not any(fnmatch.fnmatch(f, pattern) for pattern in mine)]
    assert not missing, f"not in the wheel (add a pattern to package-data app.resources): {missing}"


def test_the_desktop_entry_names_the_shipped_icon():
    entry = (REPO / "packaging" / "xmodal.desktop").read_text()
    icon = next(line.split("=", 1)[1] for line in entry.splitlines() if line.startswith("Icon="))
    assert (REPO / "resources" / "icons" / f"{icon}.svg").exists()
