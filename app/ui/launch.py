"""Start the desktop window (``xmodal`` without a subcommand).

``launch([])`` opens the window on the demo data: the synthetic performer's C3D
markers, with the folder of its five simulated MTx exports opened beside it so the
measured-over-virtual overlay shows.  ``launch([FILE])`` opens FILE instead.
``launch(["--smoke-test", FILE?])`` opens the demo data (or FILE), plays one
second, closes and returns 0, or non-zero if anything went wrong (an error dialog,
an exception in a slot, a load that never finished); packagers run it on frozen builds.
The window's shell paints first; :class:`~app.ui.window.startup.Startup` builds the rest
after it, with progress in the status bar.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from pathlib import Path

IMPORTED_AT = time.perf_counter()

from PySide6.QtCore import QEvent, QObject, QTimer  # noqa: E402 - after the start time
from PySide6.QtGui import QIcon  # noqa: E402
from PySide6.QtWidgets import QApplication, QMessageBox, QWidget  # noqa: E402

from app.ui.display_check import display_problem  # noqa: E402

SMOKE_PLAY_S = 1.0
SMOKE_TIMEOUT_S = 120.0
USAGE = "usage: xmodal [FILE] | xmodal --replay RECORDING | xmodal --smoke-test [FILE]"


def _application() -> QApplication:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("xmodal")
    app.setOrganizationName("xmodal")
    app.setDesktopFileName("xmodal")
    app.setWindowIcon(_icon())
    return app


def _icon() -> QIcon:
    """The window icon, every rendered size of resources/icons/xmodal.svg (the desktop picks one)."""
    from app.paths import resources_dir
    icon = QIcon()
    for png in sorted((resources_dir() / "icons").glob("xmodal-*.png")):
        icon.addFile(str(png))
    return icon


def _usage_error(line: str) -> None:
    """One line on stderr, exit 2 (the project's answer to bad arguments)."""
    print(line, file=sys.stderr)
    raise SystemExit(2)


def _parse(argv: list[str]) -> tuple[bool, str | None, str | None]:
    """(smoke test, file to open, recording to replay as the live device)."""
    replay = None
    if argv and argv[0] == "--replay":
        if len(argv) != 2 or argv[1].startswith("-"):
            _usage_error(f"xmodal: error: --replay takes one RECORDING; {USAGE}")
        if not Path(argv[1]).exists():
            _usage_error(f"xmodal: error: {argv[1]}: no such file or folder to replay")
        return False, None, argv[1]
    smoke = bool(argv) and argv[0] == "--smoke-test"
    rest = argv[1:] if smoke else argv
    if len(rest) > 1 or any(a.startswith("-") for a in rest):
        _usage_error(f"xmodal: error: unexpected arguments {rest!r}; {USAGE}")
    return smoke, (rest[0] if rest else None), replay


def replay_when_ready(window, recording: str) -> None:
    """Connect the window's capture panel to ``recording`` replayed as the device (``xmodal --replay``):
    the same port the panel offers (:func:`~app.state.capture.device.replay_port`)."""
    from app.state.capture.device import replay_port

    if not getattr(window, "composed", False):
        return
    window.workspaces.switch("capture")
    capture = window.panels["capture"]
    capture.form.choose_port(replay_port(Path(recording).resolve()))
    capture.connect_device()


def launch(argv: list[str]) -> int:
    """Run the window; returns the process exit code (2 when no window can open here, with one line why)."""
    smoke, path, replay = _parse(list(argv))
    problem = "" if QApplication.instance() is not None else display_problem()
    if problem:
        print(problem, file=sys.stderr)
        return 2
    app = _application()
    from app.ui.window.main_window import MainWindow
    from app.ui.window.startup import Startup
    window = MainWindow(compose=False)  # the shell: paints at once; Startup builds the rest after
    startup = Startup(window, path)
    failures: list[str] = []

    def on_exception(kind, value, tb):  # an exception in a slot: a dialog, not a dead window
        text = "".join(traceback.format_exception(kind, value, tb))
        failures.append(text)
        print(text, file=sys.stderr)
        if not smoke:
            QMessageBox.critical(window, "xmodal: internal error",
                                 f"{kind.__name__}: {value}\n\nThis is a bug in xmodal; the details are on "
                                 "the terminal. Your files were not changed.")

    previous_hook, sys.excepthook = sys.excepthook, on_exception
    if os.environ.get("XMODAL_STARTUP_REPORT"):
        _report_startup(app, window, startup)
    if not smoke and not os.environ.get("XMODAL_NO_WARMUP"):
        # after the first paint and the files: the search kernels compile while the user looks around
        startup.ready.connect(lambda: window.composed and window.panels["retrieval"].warm_up.start())
    if replay:
        startup.ready.connect(lambda: replay_when_ready(window, replay))
    try:
        window.show()
        startup.start_when_shown()
        if not smoke:
            return app.exec()
        return _smoke(app, window, startup, failures)
    finally:
        startup.shutdown()
        sys.excepthook = previous_hook


class _FirstPaint(QObject):
    """Prints when ``window`` (any widget in it) is first painted (for benchmarks/bench_startup.py)."""

    def __init__(self, what: str, window: QWidget, parent: QObject):
        super().__init__(parent)
        self.what, self.window = what, window

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        if event.type() == QEvent.Type.Paint and isinstance(watched, QWidget) and \
                (watched is self.window or self.window.isAncestorOf(watched)):
            QApplication.instance().removeEventFilter(self)
            watched.removeEventFilter(self)
            _report(self.what)
        return False


def _report(what: str) -> None:
    print(f"xmodal startup: {what} {time.perf_counter() - IMPORTED_AT:.3f} s after import", flush=True)


def _report_startup(app: QApplication, window, startup) -> None:
    """With XMODAL_STARTUP_REPORT set: print when the window, the whole window and the 3D view are first
    painted and when the data is shown."""
    app.installEventFilter(_FirstPaint("first paint of the window", window, window))

    def composed():
        _report("window composed")
        window.view3d.plotter.interactor.installEventFilter(_FirstPaint("first paint of the 3D view",
                                                                        window.view3d, window))
        window.files.idle.connect(lambda: _report("files loaded and shown"))
    startup.composed.connect(composed)
    startup.runner.progress.connect(lambda _d, _t, message: _report(f"step: {message}"))
    startup.stage.connect(lambda message: _report(f"step: {message}"))


def expected_frames(rate: float) -> float:
    """Frames :data:`SMOKE_PLAY_S` of playback should show: the clock ticks at the data's rate, at most
    :data:`~app.ui.playback.clock.MAX_TICK_HZ` (a 120 Hz take shows every other frame by design)."""
    from app.ui.playback.clock import MAX_TICK_HZ
    return SMOKE_PLAY_S * min(rate, MAX_TICK_HZ)


def min_share() -> float:
    """Share of :func:`expected_frames` the smoke test must show: ``$XMODAL_SMOKE_MIN_SHARE``, default 0.5
    (the unit tests set 0: their machine's load is no property of the code)."""
    try:
        return float(os.environ.get("XMODAL_SMOKE_MIN_SHARE", "0.5"))
    except ValueError:
        return 0.5


def _smoke(app: QApplication, window, startup, failures: list[str]) -> int:
    """Wait for the loads, play SMOKE_PLAY_S seconds, close; 0 only if nothing failed."""
    result = {"code": 1, "why": "timed out waiting for the files to load"}

    def start_playing():
        if result.get("started"):
            return
        result["started"] = True
        if window.errors or window.session.document is None:
            result["why"] = "; ".join(window.errors) or "nothing was opened"
            app.quit()
            return
        window.clock.play()
        QTimer.singleShot(int(SMOKE_PLAY_S * 1000), finish)

    def finish():
        shown, dropped = window.clock.ticks, window.clock.dropped
        window.clock.pause()
        doc = window.session.document
        if window.errors or failures:
            result["why"] = "; ".join(window.errors) or failures[-1].strip().splitlines()[-1]
        elif shown == 0:
            result["why"] = "playback showed no frame"
        elif shown < expected_frames(doc.rate) * min_share():  # under half the screen's pace: not usable
            result["why"] = (f"played {SMOKE_PLAY_S:g} s: {shown} frames shown, {dropped} dropped; fewer than "
                             f"{min_share():g} of the {expected_frames(doc.rate):.0f} it should show")
        else:
            result.update(code=0, why=f"opened {Path(doc.path).name} ({doc.n_frames} frames at {doc.rate:g} Hz"
                                      f"{', Xsens overlay' if window.session.overlay else ''}); played "
                                      f"{SMOKE_PLAY_S:g} s: {shown} of {expected_frames(doc.rate):.0f} frames "
                                      f"shown, {dropped} skipped")
        app.quit()

    def when_idle():
        if not window.files.loader.busy:
            QTimer.singleShot(0, start_playing)

    def when_ready():
        if not window.composed:  # the start-up failed (it showed why): start_playing reports it
            QTimer.singleShot(0, start_playing)
            return
        window.files.idle.connect(when_idle)
        when_idle()
    startup.ready.connect(when_ready)
    QTimer.singleShot(int(SMOKE_TIMEOUT_S * 1000), app.quit)
    app.exec()
    window.close()
    print(f"xmodal smoke test: {'ok' if result['code'] == 0 else 'FAILED'}: {result['why']}",
          file=sys.stdout if result["code"] == 0 else sys.stderr)
    return result["code"]
