"""The main window: composes the session, the views and the actions; holds no logic of its own.

Layout: the 3D view in the centre, the plots (with the Xsens overlay controls)
docked right, the inspector docked left, the transport bar at the bottom.
Docks, geometry, recent files and view options persist in QSettings.
"""

from __future__ import annotations

from pathlib import Path

import gc

from pyqtgraph.util.garbage_collector import GarbageCollector
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QCloseEvent, QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QDockWidget, QMainWindow, QMessageBox, QToolBar, QVBoxLayout, QWidget

from app.ui.window.file_controller import FileController
from app.ui.inspect.inspector import InspectorPanel
from app.ui.playback.clock import PlaybackClock
from app.ui.plots.panel import PlotsPanel
from app.ui.session import Session
from app.ui.settings import app_settings, restore_options, save_options
from app.ui.inspect.sync_panel import SyncPanel
from app.ui.playback.transport import TransportBar
from app.ui.view3d.view import View3D
from app.ui.window.actions import WindowActions

STATE_VERSION = 1


class MainWindow(QMainWindow):
    """xmodal's inspector window."""

    def __init__(self, settings: QSettings | None = None):
        super().__init__()
        self.setWindowTitle("xmodal")
        self.setAcceptDrops(True)
        # Python's cyclic GC runs in whichever thread happens to allocate; in a loader thread it would
        # destroy dead Qt objects (old plot items, closed widgets) off the GUI thread, which deadlocked
        # (gdb: ~QObject in the worker waiting for the GIL).  Collect on a GUI-thread timer instead.
        self._garbage = GarbageCollector(interval=1.0)
        self.settings = settings or app_settings()
        self.session = Session(self)
        self.clock = PlaybackClock(self.session, self)
        self.files = FileController(self.session, self.settings, self)
        self.view3d = View3D(self.session)
        self.plots = PlotsPanel(self.session)
        self.sync = SyncPanel(self.session)
        self.inspector = InspectorPanel(self.session)
        self.transport = TransportBar(self.session, self.clock)
        self.setCentralWidget(self.view3d)
        self._dock("Plots", self._stack(self.sync, self.plots), Qt.DockWidgetArea.RightDockWidgetArea)
        self._dock("Inspector", self.inspector, Qt.DockWidgetArea.LeftDockWidgetArea)
        bar = QToolBar("Playback")
        bar.setObjectName("playback")
        bar.setMovable(False)
        bar.addWidget(self.transport)
        self.addToolBar(Qt.ToolBarArea.BottomToolBarArea, bar)
        self.error_box: QMessageBox | None = None
        self.errors: list[str] = []
        self.actions_ = WindowActions(self)
        from app.ui.window.panels import install_panels  # capture, retrieval, paired playback, evaluation (issue 6)
        self.panels = install_panels(self, self.session)
        self.files.error.connect(self.show_error)
        self.session.motionChanged.connect(self._on_session_motion)
        restore_options(self.settings, self.session)
        self._restore_layout()

    @staticmethod
    def _stack(*widgets: QWidget) -> QWidget:
        holder = QWidget()
        layout = QVBoxLayout(holder)
        layout.setContentsMargins(0, 0, 0, 0)
        for widget in widgets:
            layout.addWidget(widget, 1 if isinstance(widget, PlotsPanel) else 0)
        return holder

    def _dock(self, title: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(title.lower())
        dock.setWidget(widget)
        self.addDockWidget(area, dock)
        return dock

    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        if geometry is not None:
            self.restoreGeometry(geometry)
        else:
            self.resize(1500, 900)
        state = self.settings.value("window/state")
        if state is not None:
            self.restoreState(state, STATE_VERSION)
        else:
            self.resizeDocks([self.findChild(QDockWidget, "plots")], [620], Qt.Orientation.Horizontal)
            self.resizeDocks([self.findChild(QDockWidget, "inspector")], [250], Qt.Orientation.Horizontal)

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
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event: QDropEvent) -> None:  # noqa: N802 - Qt override
        paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
        for path in paths:
            self.open_path(path)
        event.acceptProposedAction()

    def open_path(self, path: str | Path) -> None:
        """Open a motion file (or a session file) as if chosen in File ▸ Open."""
        if str(path).endswith(".xmodal.json"):
            self.actions_.open_session_file(path)
        else:
            self.files.open(path)

    # -- closing --------------------------------------------------------------------------------
    def closeEvent(self, event: QCloseEvent) -> None:  # noqa: N802 - Qt override
        self.clock.pause()
        self.files.shutdown()
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState(STATE_VERSION))
        save_options(self.settings, self.session)
        self.settings.sync()
        self.view3d.shutdown()
        self._garbage.timer.stop()
        gc.collect()  # on the GUI thread, while no loader runs
        super().closeEvent(event)
