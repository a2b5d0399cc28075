"""Start-up in the order a person sees it: the window paints first, everything heavy comes after, with progress.

The window's shell (``MainWindow(compose=False)``: title, size, an empty menu bar,
a status bar) imports nothing heavier than PySide6 and paints within a second of
the process starting.  :class:`Startup` then

1. imports the modules the window is built from (:data:`~app.ui.window.main_window.COMPOSITION_MODULES`:
   VTK, pyqtgraph, scipy, numba -- seconds of imports) in a worker thread, so the
   window repaints, moves and resizes meanwhile, and prepares the demo data there
   too (written once, then only found in the user cache);
2. builds the window on the GUI thread, one stage per event
   (:attr:`~app.ui.window.main_window.MainWindow.COMPOSE_STAGES`), the progress bar
   advancing between them;
3. opens the file asked for (or the demo take with its Xsens recording, started before
   the last stage so that its read overlaps the panels' construction) in the file
   loader's own workers, and emits ``ready``.

A window closed while starting stops at the next step.  A start-up that fails
(a module missing from a broken install) says so in the window, in one line.
"""

from __future__ import annotations

import importlib

from PySide6.QtCore import QObject, QTimer, Signal

from app.ui.window.main_window import COMPOSITION_MODULES, MainWindow
from app.ui.workers.tasks import TaskRunner

POLL_MS = 10
SHOW_WAIT_MS = 1000  # a window manager that never exposes the window (minimised at start) does not stall us


def prepare(state, demo: bool):
    """Import the window's modules (worker thread); prepare the demo data if ``demo``.

    Returns
    -------
    tuple of (DemoPaths or None, str)
        The demo data's paths (None when not asked for or not written) and the problem
        that stopped it ("" when none): a demo that cannot be written still leaves a window.
    """
    steps = len(COMPOSITION_MODULES) + 1
    for done, (module, what) in enumerate(COMPOSITION_MODULES):
        state.progress(done, steps, f"loading {what} …")
        importlib.import_module(module)
    if not demo:
        return None, ""
    state.progress(steps - 1, steps, "preparing the demo data …")
    try:
        from app.io.demo_files import ensure_demo_data
        return ensure_demo_data(), ""
    except Exception as exc:  # a read-only cache folder, a full disk: the window opens empty and says why
        return None, f"could not prepare the demo data: {exc}"


class Startup(QObject):
    """Bring the shell ``window`` to a whole window and open ``path`` (None: the demo data) in it.

    Signals
    -------
    composed()
        The window is whole (its views, docks and menus exist); its files are being opened.
    ready()
        The initial files were asked for (they load in the file loader's workers), or the start-up
        failed (the window is not composed then and shows why).
    """

    composed = Signal()
    ready = Signal()
    stage = Signal(str)  # a composition stage about to be built (for the start-up report)

    def __init__(self, window: MainWindow, path: str | None):
        super().__init__(window)
        self.window = window
        self.path = path
        self.demo = None
        self._problem = ""
        self.runner = TaskRunner(self)
        self.runner.progress.connect(self._on_progress)
        self._steps = len(COMPOSITION_MODULES) + 1 + len(MainWindow.COMPOSE_STAGES)

    def start_when_shown(self) -> None:
        """Start once the window is on screen (painted), at the latest after :data:`SHOW_WAIT_MS`.

        The worker's imports hold the GIL most of the time; started before the first paint, they
        slowed it by half a second (every event that reaches Python code waits for the GIL).
        """
        self._waited = 0

        def poll() -> None:
            handle = self.window.windowHandle()
            self._waited += POLL_MS
            if (handle is not None and handle.isExposed()) or self._waited >= SHOW_WAIT_MS:
                QTimer.singleShot(0, self.start)  # one more turn: the expose's paint comes first
            else:
                QTimer.singleShot(POLL_MS, poll)
        QTimer.singleShot(0, poll)

    def start(self) -> None:
        """Start the imports in the worker (returns at once)."""
        self.window.show_progress(0, self._steps, "starting …")
        self.runner.start(prepare, self.path is None, on_done=self._on_prepared, on_error=self._on_failed,
                          what="xmodal's start-up")

    def _on_progress(self, done: int, _total: int, message: str) -> None:
        self.window.show_progress(done, self._steps, message)

    def _on_failed(self, message: str) -> None:
        self.window.show_progress(0, 1, message)
        self.window.show_error(message)
        self.ready.emit()  # nothing more will come; the smoke test reads the error

    def _on_prepared(self, result) -> None:
        self.demo, self._problem = result
        self._compose(0)

    def _compose(self, stage: int) -> None:
        """One stage per event, so the progress bar (and a close) are seen between them."""
        window = self.window
        if window.closed:
            return
        stages = MainWindow.COMPOSE_STAGES
        if stage < len(stages):
            window.show_progress(len(COMPOSITION_MODULES) + 1 + stage, self._steps, f"building {stages[stage]} …")
            self.stage.emit(f"building {stages[stage]}")
            QTimer.singleShot(0, lambda: self._build(stage))
            return
        if not window.files.loader.busy:  # else the bar now says which files are being read
            window.show_progress(self._steps, self._steps, "")
            window.load_bar.hide()
        self.composed.emit()
        self._open()

    def _build(self, stage: int) -> None:
        if self.window.closed:
            return
        if stage == len(MainWindow.COMPOSE_STAGES) - 1 and self.path is None:
            # The demo files start loading before the last stage, so the loader's workers read them while
            # the panels are built.  Safe: this stage runs in this same event, so no result is applied (they
            # are queued signals) before the window is whole.
            self._open_demo()
        self.window.compose_stage(stage)
        self._compose(stage + 1)

    def _open_demo(self) -> None:
        if self.demo is not None and not self._problem:
            self.window.files.open(self.demo.c3d)
            self.window.files.open_measured(self.demo.xsens)

    def _open(self) -> None:
        window = self.window
        if self._problem:
            window.show_error(self._problem)
        elif self.path is not None:
            window.open_path(self.path)
        self.ready.emit()

    def shutdown(self) -> None:
        """Wait for the import worker (it holds no resources; a closed window just stops using it)."""
        self.runner.shutdown()
