"""The main window: composes the session, the views and the actions; holds no logic of its own.

Layout: document tabs in the centre (the 3D view first; paired playback and the
evaluation open as further tabs, so they never resize the window), docks around
them arranged per workspace (:mod:`app.ui.window.workspaces`: inspect, capture,
retrieve), the transport bar at the bottom.  Geometry, each workspace's dock
arrangement, recent files and view options persist in QSettings.

Start-up: ``MainWindow(compose=False)`` is the shell that paints before anything heavy
is imported; :mod:`app.ui.window.startup` imports :data:`COMPOSITION_MODULES` in a
worker and calls :meth:`MainWindow.compose_stage` for each stage.  ``MainWindow()``
(tests, scripts) composes at once.

Where new UI goes: :meth:`MainWindow.add_dock` for a panel (named workspaces),
:meth:`MainWindow.add_document` for a large view beside the 3D view, a
:class:`~app.ui.view3d.layers.SceneLayer` for a drawing in the 3D view; what a panel wants
shown on the plots is a model the plots panel draws (as the query range,
:class:`~app.state.time_range.TimeRange`, see docs/architecture.md "Models and events").
"""

from __future__ import annotations

import gc
from pathlib import Path

from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QCloseEvent, QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QDockWidget, QLabel, QMainWindow, QMessageBox, QProgressBar, QVBoxLayout, QWidget

from app.ui.settings import app_settings, restore_options, save_options

DEFAULT_SIZE = (1500, 900)  # shrunk to the screen's available area
MINIMUM_SIZE = (1024, 640)
# What the composed window is built from (VTK, pyqtgraph, scipy, numba: seconds of imports).  The shell
# window imports none of them, so it paints at once; app.ui.window.startup imports them in a worker.
COMPOSITION_MODULES = (("pyqtgraph", "the plots"), ("app.ui.session", "the session"),
                       ("app.ui.plots.panel", "the plots"), ("app.ui.view3d.view", "the 3D view (VTK)"),
                       ("app.ui.window.actions", "the menus"), ("app.ui.window.file_controller", "the file reader"),
                       ("app.ui.window.panels", "the capture and retrieval panels"))


class MainWindow(QMainWindow):
    """xmodal's inspector window.

    ``MainWindow()`` is the whole window.  ``MainWindow(compose=False)`` is its shell (title, size,
    an empty menu bar, a status bar with a progress bar and a "starting" note) that paints at once;
    :meth:`compose` (or its stages, :data:`COMPOSE_STAGES`, one event each) builds the rest.
    """

    COMPOSE_STAGES = ("the session and the file reader", "the 3D view and the plots", "the menus and panels")

    def __init__(self, settings: QSettings | None = None, compose: bool = True):
        super().__init__()
        self.setWindowTitle("xmodal")
        self.setAcceptDrops(True)
        self.settings = settings or app_settings()
        self.composed = False
        self.closed = False
        self.error_box: QMessageBox | None = None
        self.errors: list[str] = []
        self.starting = QLabel("Starting xmodal …")  # the central widget until the 3D view replaces it
        self.starting.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setCentralWidget(self.starting)
        self.menuBar()  # empty until composed, so the content does not shift down when the menus arrive
        self._build_status_bar()
        self._restore_geometry()
        if compose:
            self.compose()

    def compose(self) -> None:
        """Build every view, dock and panel (all stages at once)."""
        for stage in range(len(self.COMPOSE_STAGES)):
            self.compose_stage(stage)

    def compose_stage(self, stage: int) -> None:
        """Build stage ``stage`` of :data:`COMPOSE_STAGES` (in order; the last one leaves the window whole)."""
        (self._compose_state, self._compose_views, self._compose_panels)[stage]()

    def _compose_state(self) -> None:
        from pyqtgraph.util.garbage_collector import GarbageCollector

        from app.state.capture.model import CaptureState
        from app.state.retrieval.model import RetrievalState
        from app.state.time_range import TimeRange
        from app.ui.playback.clock import PlaybackClock
        from app.ui.session import Session
        from app.ui.window.file_controller import FileController

        # Python's cyclic GC runs in whichever thread happens to allocate; in a loader thread it would
        # destroy dead Qt objects (old plot items, closed widgets) off the GUI thread, which deadlocked
        # (gdb: ~QObject in the worker waiting for the GIL).  Collect on a GUI-thread timer instead.
        self._garbage = GarbageCollector(interval=1.0)
        self.session = Session(self)
        # the Qt-free state beside the session that the docks share (app.state; adapters in app.ui.models)
        self.retrieval_state = RetrievalState()
        self.capture_state = CaptureState()
        self.query_range = TimeRange()  # the retrieval query's time range, drawn and dragged on the plots
        self.plots_range = TimeRange()  # the time range the plots show (the calibration's fit window)
        self.clock = PlaybackClock(self.session, self)
        self.files = FileController(self.session, self.settings, self)
        self.files.loading.connect(self._on_loading)
        self.files.loader.busyChanged.connect(self._on_busy)

    def _compose_views(self) -> None:
        from PySide6.QtWidgets import QTabWidget, QToolBar

        from app.ui.inspect.inspector import InspectorPanel
        from app.ui.inspect.sync_panel import SyncPanel
        from app.ui.playback.transport import TransportBar
        from app.ui.plots.live import LiveFollower
        from app.ui.plots.panel import PlotsPanel
        from app.ui.view3d.view import View3D
        from app.ui.window.workspaces import WORKSPACES, Workspaces

        self.view3d = View3D(self.session)
        from app.ui.view3d.measured_units_layer import MeasuredUnits
        self.measured_units = MeasuredUnits(self.session, self.view3d, self)  # a recording's units on the take
        self.plots = PlotsPanel(self.session, self.query_range, self.plots_range)
        self.plots.show_opening(list(getattr(self, "_loading", [])))
        # the plots follow a live preview
        self.live_plots = LiveFollower(self.plots.live_curves, self.capture_state, self.plots)
        self.sync = SyncPanel(self.session, self.capture_state)
        self.inspector = InspectorPanel(self.session)
        self.transport = TransportBar(self.session, self.clock)
        self.documents = QTabWidget()
        self.documents.setDocumentMode(True)
        self.documents.addTab(self.view3d, "3D view")
        self.documents.tabBar().setAutoHide(True)  # no tab bar while the 3D view is the only document
        self.setCentralWidget(self.documents)  # deletes the "starting" note
        self.starting = None
        self.workspaces = Workspaces(self, self.settings)
        self.setDockOptions(QMainWindow.DockOption.AnimatedDocks | QMainWindow.DockOption.AllowTabbedDocks)
        self.add_dock("Plots", self._stack(self.sync, self.plots), Qt.DockWidgetArea.RightDockWidgetArea,
                      tuple(WORKSPACES))
        self.add_dock("Inspector", self.inspector, Qt.DockWidgetArea.LeftDockWidgetArea, ("inspect",))
        bar = QToolBar("Playback")
        bar.setObjectName("playback")
        bar.setMovable(False)
        bar.addWidget(self.transport)
        self.addToolBar(Qt.ToolBarArea.BottomToolBarArea, bar)

    def _compose_panels(self) -> None:
        from app.ui.window.actions import WindowActions
        from app.ui.window.panels import install_panels  # capture, retrieval, paired playback, evaluation

        self.actions_ = WindowActions(self)
        self.panels = install_panels(self, self.session)
        self.files.error.connect(self.show_error)
        # a file opened (File ▸ Open, "Open at excerpt", a take just recorded) is shown, not left behind the
        # Paired playback or Evaluation tab
        self.files.opened.connect(lambda _path: self.show_document(self.view3d))
        self.session.motionChanged.connect(self._on_session_motion)
        restore_options(self.settings, self.session)
        self.workspaces.restore_last()
        self.composed = True

    @staticmethod
    def _stack(*widgets: QWidget) -> QWidget:
        holder = QWidget()
        layout = QVBoxLayout(holder)
        layout.setContentsMargins(0, 0, 0, 0)
        for widget in widgets:
            layout.addWidget(widget, 1 if widget is widgets[-1] else 0)  # the last (the plots) takes the room
        return holder

    def add_dock(self, title: str, widget: QWidget, area: Qt.DockWidgetArea, workspaces) -> QDockWidget:
        """Dock ``widget`` as ``title`` in ``area``, part of ``workspaces`` (names of :data:`WORKSPACES`).

        A dock that shares an area with another of its workspaces is tabbed with it, so a workspace's
        docks never stack up into slivers.
        """
        dock = QDockWidget(title, self)
        dock.setObjectName(title.lower().replace(" ", "_"))
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        for other, spaces in self.workspaces.docks.values():
            if self.dockWidgetArea(other) == area and spaces & set(workspaces):
                self.tabifyDockWidget(other, dock)
                break
        self.workspaces.add_dock(dock, workspaces)
        return dock

    def add_document(self, title: str, widget: QWidget) -> int:
        """Add ``widget`` as a document tab beside the 3D view (shown with :meth:`show_document`)."""
        return self.documents.addTab(widget, title)

    def show_document(self, widget: QWidget) -> None:
        """Bring document ``widget`` to the front (the window keeps its size)."""
        self.documents.setCurrentWidget(widget)

    def _restore_geometry(self) -> None:
        self.setMinimumSize(*MINIMUM_SIZE)
        geometry = self.settings.value("window/geometry")
        if geometry is None or not self.restoreGeometry(geometry):
            screen = self.screen().availableGeometry() if self.screen() else None
            width, height = DEFAULT_SIZE
            if screen is not None:
                width, height = min(width, screen.width()), min(height, screen.height())
            self.resize(max(width, MINIMUM_SIZE[0]), max(height, MINIMUM_SIZE[1]))

    def _build_status_bar(self) -> None:
        """While the window starts and while files load (in workers, after the window is painted) a bar
        says what is going on."""
        self.load_label = QLabel("")
        self.load_bar = QProgressBar()
        self.load_bar.setRange(0, 0)  # busy: a file read reports no steps
        self.load_bar.setMaximumWidth(160)
        self.load_bar.hide()
        bar = self.statusBar()
        bar.addWidget(self.load_label, 1)
        bar.addPermanentWidget(self.load_bar)
        self._loading: list[str] = []

    def show_progress(self, done: int, total: int, message: str) -> None:
        """Start-up progress in the status bar (``total`` 0: busy); the "starting" note says it too."""
        self.load_bar.setRange(0, total)
        self.load_bar.setValue(done)
        self.load_bar.show()
        self.load_label.setText(message)
        if self.starting is not None:
            self.starting.setText(f"Starting xmodal: {message}")

    def _on_loading(self, path: str) -> None:
        self._loading.append(Path(path).name)
        self.load_label.setText("opening " + ", ".join(self._loading) + " …")
        if getattr(self, "plots", None) is not None:  # the demo starts loading before the panels are built
            self.plots.show_opening(self._loading)
        self.load_bar.setRange(0, 0)
        self.load_bar.show()

    def _on_busy(self, running: bool) -> None:
        if not running:
            self._loading = []
            if getattr(self, "plots", None) is not None:
                self.plots.show_opening([])
            self.load_label.setText("")
            self.load_bar.hide()

    def _on_session_motion(self) -> None:
        doc = self.session.document
        self.setWindowTitle(f"xmodal — {doc.path.name}" if doc else "xmodal")

    def show_error(self, message: str) -> None:
        """A non-blocking dialog naming the file and the problem (also kept in :attr:`errors`)."""
        self.errors.append(message)
        if self.error_box is not None:
            self.error_box.close()
        self.error_box = QMessageBox(QMessageBox.Icon.Warning, "xmodal", message, QMessageBox.StandardButton.Ok,
                                     self)
        self.error_box.open()

    # -- drag and drop --------------------------------------------------------------------------
    def dragEnterEvent(self, event: QDragEnterEvent) -> None:  # noqa: N802 - Qt override
        if self.composed and event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event: QDropEvent) -> None:  # noqa: N802 - Qt override
        paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
        for path in paths:
            self.open_path(path)
        event.acceptProposedAction()

    def open_path(self, path: str | Path, as_document: bool = False) -> None:
        """Open a motion file (or a session file) as if chosen in File ▸ Open.

        ``as_document`` True opens an Xsens recording as the shown file even while a mocap file is shown
        (a finished take); False lets it become that file's overlay, as a dropped recording does.
        """
        if str(path).endswith(".xmodal.json"):
            self.actions_.open_session_file(path)
        else:
            self.files.open(path, as_document=as_document)

    # -- closing --------------------------------------------------------------------------------
    def closeEvent(self, event: QCloseEvent) -> None:  # noqa: N802 - Qt override
        self.closed = True  # a start-up still under way stops composing
        self.settings.setValue("window/geometry", self.saveGeometry())
        if not self.composed:  # closed while starting: nothing else to save or stop yet
            self.settings.sync()
            super().closeEvent(event)
            return
        self.clock.pause()
        self.files.shutdown()
        self.actions_.export_tasks.shutdown()  # an export being written is finished, not cut off
        self.workspaces.save()
        save_options(self.settings, self.session)
        self.settings.sync()
        self.view3d.shutdown()
        self._garbage.timer.stop()
        gc.collect()  # on the GUI thread, while no loader runs
        super().closeEvent(event)
