"""The layer rules: app.core, app.io and app.state never import Qt (or anything that does).

The static rules are import-linter contracts in pyproject.toml ([tool.importlinter]), run here as
``lint-imports``; the run-time check below also catches imports made lazily (inside functions or
through importlib), which a static graph does not see."""

import os
import pkgutil
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import app

QT_MODULES = ("PySide6", "PyQt5", "PyQt6", "pyqtgraph", "pyvista", "pyvistaqt", "vtk", "qtpy")


def _all_modules(package: str) -> list[str]:
    """Every module of ``package``, subpackages included (the prefix lets walk_packages recurse into them)."""
    root = Path(app.__file__).parent / package.split(".")[1]
    return [m.name for m in pkgutil.walk_packages([str(root)], prefix=f"{package}.")]


def test_core_io_and_state_do_not_load_qt():
    modules = (_all_modules("app.core") + _all_modules("app.io") + _all_modules("app.state")
               + _all_modules("app.commands") + _all_modules("app.experiments"))
    assert len(modules) > 5, "the walk found too few modules; the test would prove nothing"
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        f"bad = sorted(k for k in sys.modules if k.split('.')[0] in {QT_MODULES!r})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"Qt-side modules loaded below app.ui: {out.stdout.strip()}"


def test_the_check_itself_sees_qt():
    """Guard against a vacuous rule: importing PySide6 must be detected."""
    code = "import PySide6.QtCore, sys; print('PySide6' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


def test_core_does_no_file_or_device_io():
    """app.core computes; reading resources, files and ports belongs to app.io."""
    import re
    root = Path(app.__file__).parent / "core"
    forbidden = re.compile(r"^\s*(from|import)\s+(app\.io|app\.paths|app\.ui|tomllib|ezc3d|serial)\b", re.M)
    offenders = [str(p.relative_to(root)) for p in root.rglob("*.py") if forbidden.search(p.read_text())]
    assert not offenders, f"file/device imports in app.core: {offenders}"


REPO = Path(app.__file__).parent.parent


def _lint_imports(cwd: Path, config: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    assert exe, "lint-imports not found: install the test extra (pip install -e .[test])"
    env = dict(os.environ, PYTHONPATH=str(cwd))
    return subprocess.run([exe, "--config", str(config), "--no-cache"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_import_contracts_hold():
    """Every [tool.importlinter] contract in pyproject.toml is kept (a broken one names the import chain)."""
    out = _lint_imports(REPO, REPO / "pyproject.toml")
    assert out.returncode == 0, f"import contracts broken:\n{out.stdout[-4000:]}{out.stderr[-2000:]}"
    assert "0 broken" in out.stdout and " kept" in out.stdout


def test_lint_imports_reports_a_broken_contract(tmp_path):
    """Guard against a vacuous check: a package whose core imports Qt must fail the same way."""
    pkg = tmp_path / "layered"
    (pkg / "core").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "core" / "__init__.py").write_text("")
    (pkg / "core" / "bad.py").write_text("import PySide6.QtCore\n")
    config = tmp_path / "pyproject.toml"
    config.write_text(textwrap.dedent("""
        [tool.importlinter]
        root_package = "layered"
        include_external_packages = true

        [[tool.importlinter.contracts]]
        name = "core without Qt"
        type = "forbidden"
        source_modules = ["layered.core"]
        forbidden_modules = ["PySide6"]
    """))
    out = _lint_imports(tmp_path, config)
    assert out.returncode != 0 and "BROKEN" in out.stdout, out.stdout + out.stderr
