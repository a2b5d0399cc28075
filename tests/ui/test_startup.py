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


# -- issue 12: the window paints first, the heavy parts load after it (app.ui.window.startup) ----------------

HEAVY = ("pyvista", "vtkmodules", "pyqtgraph", "scipy", "numba", "app.ui.session")
SHELL_SCRIPT = r'''
import sys
from PySide6.QtCore import QEvent, QObject
from PySide6.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from app.ui.window.main_window import MainWindow
window = MainWindow(compose=False)
painted = []
class Paints(QObject):
    def eventFilter(self, watched, event):
        if event.type() == QEvent.Type.Paint:
            painted.append(type(watched).__name__)
        return False
filt = Paints()
app.installEventFilter(filt)
window.show()
for _ in range(50):
    app.processEvents()
print("painted", len(painted))
print("heavy", *sorted(m for m in sys.modules if m.split(".")[0] in {h.split(".")[0] for h in HEAVY} and
                       any(m == h or m.startswith(h + ".") for h in HEAVY)))
'''


def test_the_shell_window_paints_without_the_heavy_modules():
    """What the first paint waits for: PySide6 and the shell, none of VTK, pyqtgraph, scipy, numba."""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, "-c", f"HEAVY = {HEAVY!r}\n" + SHELL_SCRIPT], cwd=REPO, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = dict(line.split(" ", 1) if " " in line else (line, "") for line in out.stdout.splitlines())
    assert int(lines["painted"]) > 0, out.stdout
    assert lines["heavy"].strip() == "", f"imported before the first paint: {lines['heavy']}"


def test_startup_composes_after_the_first_paint_then_opens_the_file(qtbot, demo):
    from PySide6.QtCore import QEvent, QObject
    from PySide6.QtWidgets import QApplication

    from app.ui.window.main_window import MainWindow
    from app.ui.window.startup import Startup

    events: list[str] = []

    class Paints(QObject):
        def eventFilter(self, watched, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint and not events:
                events.append("painted")
            return False

    window = MainWindow(compose=False)
    assert not window.composed and not hasattr(window, "view3d")
    paints = Paints()
    QApplication.instance().installEventFilter(paints)
    startup = Startup(window, str(demo.c3d))
    startup.composed.connect(lambda: events.append("composed"))
    startup.ready.connect(lambda: events.append("ready"))
    try:
        window.show()
        startup.start_when_shown()
        qtbot.waitUntil(lambda: "ready" in events, timeout=120_000)
        QApplication.instance().removeEventFilter(paints)
        assert events == ["painted", "composed", "ready"]
        assert window.composed and window.starting is None
        qtbot.waitUntil(lambda: window.session.document is not None and not window.files.loader.busy,
                        timeout=60_000)
        assert window.session.document.path.name == demo.c3d.name
        assert window.menuBar().actions(), "the menus exist once composed"
    finally:
        QApplication.instance().removeEventFilter(paints)
        startup.shutdown()
        window.close()


def test_a_window_closed_while_starting_stops_composing(qtbot):
    from app.ui.window.main_window import MainWindow
    from app.ui.window.startup import Startup

    window = MainWindow(compose=False)
    startup = Startup(window, None)
    window.show()
    startup.start()
    window.close()  # before the worker's imports come back
    try:
        qtbot.waitUntil(lambda: not startup.runner.busy, timeout=120_000)  # its result delivered, not dropped
        qtbot.wait(200)
        assert window.closed and not window.composed and not hasattr(window, "files")
    finally:
        startup.shutdown()


def test_startup_on_the_demo_data_applies_it_only_to_the_whole_window(qtbot, demo):
    """The demo files start loading before the last stage; their results reach a composed window only."""
    from app.ui.window.main_window import MainWindow
    from app.ui.window.startup import Startup

    window = MainWindow(compose=False)
    startup = Startup(window, None)
    at_composed = []
    startup.composed.connect(lambda: at_composed.append((window.session.document, window.files.loader.busy)))
    try:
        window.show()
        startup.start_when_shown()
        qtbot.waitUntil(lambda: window.composed and window.session.overlay is not None
                        and not window.files.loader.busy, timeout=120_000)
        assert at_composed == [(None, True)], at_composed  # reading, nothing applied before composed
        assert window.session.document.path.name == demo.c3d.name and not window.errors
        assert not window.load_bar.isVisible() and window.load_label.text() == ""
    finally:
        startup.shutdown()
        window.close()


def test_the_plots_say_which_file_opens_while_it_opens(qtbot, window, demo, wait_opened):
    """Issue 24, point 2: the plots said "No file is open" while the status bar said "opening demo.c3d"."""
    from app.ui.plots.panel import EMPTY_TEXT
    assert window.plots.empty.text() == EMPTY_TEXT
    window.files.open(demo.c3d)
    assert window.plots.empty.text() == "Opening demo.c3d …"
    wait_opened(window)
    assert window.plots.empty.text() == EMPTY_TEXT and window.plots.stack.currentWidget() is window.plots.graphics
