"""Issue 12, point 7: without a display (or without Qt's X11 libraries) `xmodal` says so in one line and exits 2,
instead of Qt aborting the process."""

from __future__ import annotations

import os
import subprocess
import sys

from app.ui.display_check import display_problem

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _run_without_display(*args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "QT_QPA_PLATFORM", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=120)


def test_no_display_is_one_line_and_exit_2():
    out = _run_without_display()
    assert out.returncode == 2, (out.returncode, out.stderr[-2000:])
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "DISPLAY is not set" in lines[0] and "xvfb-run" in lines[0]
    assert "Traceback" not in out.stderr and "core dumped" not in out.stderr


def test_the_headless_commands_still_work_without_a_display():
    out = _run_without_display("--version")
    assert out.returncode == 0 and "xmodal" in out.stdout


def test_missing_xcb_libraries_are_named_with_their_package():
    env = {"DISPLAY": "remote:0"}  # remote: no socket check; only the libraries decide
    line = display_problem(env, "linux", loadable=lambda lib: lib != "libxcb-cursor.so.0")
    assert "libxcb-cursor.so.0" in line and "apt install libxcb-cursor0" in line and "\n" not in line
    assert display_problem(env, "linux", loadable=lambda lib: True) == ""


def test_a_display_that_is_not_running_is_named():
    line = display_problem({"DISPLAY": ":987"}, "linux", loadable=lambda lib: True)
    assert "DISPLAY=:987" in line


def test_headless_qt_platforms_and_other_systems_need_no_check():
    assert display_problem({"QT_QPA_PLATFORM": "offscreen"}, "linux", loadable=lambda lib: False) == ""
    assert display_problem({}, "darwin", loadable=lambda lib: False) == ""
