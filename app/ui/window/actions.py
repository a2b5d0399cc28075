"""Menus, shortcuts and the dialogs behind them (open, recent, session files, exports).

Shortcuts: Space play/pause, ←/→ one frame, Shift+←/→ one second, Home/End,
Ctrl+O open, Ctrl+Shift+O open Xsens beside, L labels, F follow, T trajectory, 1/2/3 front/side/top,
0 reset camera, Ctrl+1/2/3 the inspect/capture/retrieve workspaces.  Dialog slots catch every error and show it as a dialog.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from PySide6.QtCore import QObject, Qt
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QFileDialog, QMenu

from app.state.session_file import SUFFIX, read_session_file, session_state, write_session_file
from app.ui.settings import last_folder, recent_files
from app.ui.window import exports
from app.ui.window.workspaces import WORKSPACES
from app.ui.workers.tasks import TaskRunner



class ActionHost(Protocol):
    """What the actions need of their window (the main window provides it; nothing here imports it)."""

    session: object      # app.ui.session.Session
    clock: object        # app.ui.playback.clock.PlaybackClock
    files: object        # app.ui.window.file_controller.FileController
    view3d: object       # app.ui.view3d.view.View3D
    plots: object        # app.ui.plots.panel.PlotsPanel
    settings: object     # QSettings
    workspaces: object   # app.ui.window.workspaces.Workspaces

    def open_path(self, path) -> None: ...
    def show_error(self, message: str) -> None: ...
    def menuBar(self): ...  # noqa: N802 - QMainWindow's
    def addAction(self, action) -> None: ...  # noqa: N802 - QWidget's
    def close(self) -> bool: ...

MOTION_FILTER = ("Motion files (*.c3d *.C3D *.amc *.AMC *.txt *.csv *.mvnx);;C3D (*.c3d *.C3D);;"
                 "ASF/AMC motion (*.amc *.AMC);;Xsens exports (*.txt *.csv *.mvnx);;"
                 "Reconstruction results (*.reconstruction.json *.bvh *.amc);;All files (*)")


class WindowActions(QObject):
    """Builds the menu bar of ``window`` and implements its commands."""

    def __init__(self, window: ActionHost):
        super().__init__(window)
        self.window = window
        self.export_tasks = TaskRunner(self)  # files written off the GUI thread
        session, clock, bar = window.session, window.clock, window.menuBar()
        file_menu = bar.addMenu("&File")
        self._add(file_menu, "&Open…", self.choose_file, QKeySequence.StandardKey.Open)
        self._add(file_menu, "Open Xsens folder beside…", self.choose_measured_folder, "Ctrl+Shift+O")
        self._add(file_menu, "Open Xsens file beside…", self.choose_measured_file)
        self.recent_menu = file_menu.addMenu("Open &recent")
        file_menu.addSeparator()
        self._add(file_menu, "Open &session…", self.choose_session)
        self._add(file_menu, "Sa&ve session…", self.save_session, QKeySequence.StandardKey.Save)
        file_menu.addSeparator()
        self._add(file_menu, "Export 3D view as PNG…", lambda: self._export("3D view", "PNG (*.png)",
                                                                            exports.export_view_png, "view3d"))
        self._add(file_menu, "Export plots as PNG…", lambda: self._export("plots", "PNG (*.png)",
                                                                          exports.export_plots_png, "plots"))
        self._add(file_menu, "Export plots as CSV…", lambda: self._export("plots", "CSV (*.csv)",
                                                                          exports.export_plots_csv, "plots"))
        file_menu.addSeparator()
        self._add(file_menu, "&Quit", window.close, QKeySequence.StandardKey.Quit)

        view = bar.addMenu("&View")
        self.labels = self._toggle(view, "Marker &labels", "labels", "L")
        self.follow = self._toggle(view, "&Follow the body", "follow", "F")
        self.trajectory = self._toggle(view, "Selected marker's &trajectory", "trajectory", "T")
        view.addSeparator()
        for key, name in (("1", "front"), ("2", "side"), ("3", "top"), ("0", "reset")):
            self._add(view, f"Camera: {name}", lambda _=False, n=name: window.view3d.camera_preset(n), key)
        view.addSeparator()
        self._add(view, "Clear selection", lambda: session.set_selection(""), "Esc")
        view.addSeparator()
        spaces = view.addMenu("&Workspace")
        group = QActionGroup(self)
        self.workspace_actions = {}
        for number, (name, text) in enumerate(WORKSPACES.items(), 1):
            action = self._add(spaces, text, lambda _=False, n=name: window.workspaces.switch(n), f"Ctrl+{number}")
            action.setCheckable(True)
            group.addAction(action)
            self.workspace_actions[name] = action
        window.workspaces.changed.connect(lambda n: self.workspace_actions[n].setChecked(True))

        play = bar.addMenu("&Playback")
        self.play = self._add(play, "Play / pause", clock.toggle, "Space")
        self._add(play, "Previous frame", lambda: session.step(-1), "Left")
        self._add(play, "Next frame", lambda: session.step(1), "Right")
        self._add(play, "Back one second", lambda: session.step(-round(session.rate)), "Shift+Left")
        self._add(play, "Forward one second", lambda: session.step(round(session.rate)), "Shift+Right")
        self._add(play, "Jump to start", lambda: session.set_frame(0), "Home")
        self._add(play, "Jump to end", lambda: session.set_frame(session.n_frames - 1), "End")
        self.loop = self._toggle(play, "Loop", "loop")

        window.files.recentChanged.connect(self._fill_recent)
        session.optionChanged.connect(self._on_session_option)
        self._fill_recent(recent_files(window.settings))

    def _add(self, menu: QMenu, text: str, slot, shortcut=None) -> QAction:
        action = QAction(text, self.window)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        action.triggered.connect(slot)
        menu.addAction(action)
        self.window.addAction(action)  # shortcuts work even when the menu bar is hidden
        return action

    def _toggle(self, menu: QMenu, text: str, option: str, shortcut=None) -> QAction:
        action = self._add(menu, text, lambda checked: self.window.session.set_option(option, checked), shortcut)
        action.setCheckable(True)
        action.setChecked(bool(self.window.session.options[option]))
        return action

    def _on_session_option(self, name: str, value) -> None:
        action = {"labels": self.labels, "follow": self.follow, "trajectory": self.trajectory,
                  "loop": self.loop}.get(name)
        if action is not None:
            action.setChecked(bool(value))

    def _fill_recent(self, paths: list) -> None:
        self.recent_menu.clear()
        for path in paths:
            action = self.recent_menu.addAction(Path(path).name)
            action.setToolTip(path)
            action.triggered.connect(lambda _=False, p=path: self.window.open_path(p))
        self.recent_menu.setEnabled(bool(paths))

    # -- dialogs --------------------------------------------------------------------------------
    def choose_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open motion", last_folder(self.window.settings),
                                              MOTION_FILTER)
        if path:
            self.window.open_path(path)

    def choose_measured_folder(self) -> None:
        path = QFileDialog.getExistingDirectory(self.window, "Open a folder of Xsens exports (one trial)",
                                                last_folder(self.window.settings))
        if path:
            self.window.files.open_measured(path)

    def choose_measured_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open Xsens export", last_folder(self.window.settings),
                                              "Xsens exports (*.txt *.csv *.mvnx);;All files (*)")
        if path:
            self.window.files.open_measured(path)

    def choose_session(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open session", last_folder(self.window.settings),
                                              f"xmodal sessions (*{SUFFIX});;All files (*)")
        if path:
            self.open_session_file(path)

    def open_session_file(self, path: str | Path) -> None:
        try:
            state = read_session_file(path)
        except ValueError as exc:
            self.window.show_error(str(exc))
            return
        self.window.files.restore(state)
        camera = state.get("camera")
        if camera:
            self.window.files.idle.connect(lambda: self.window.view3d.set_camera_state(camera),
                                           type=Qt.ConnectionType.SingleShotConnection)

    def save_session(self, path: str | Path | None = None) -> None:
        window = self.window
        if path is None:
            path, _ = QFileDialog.getSaveFileName(window, "Save session", last_folder(window.settings),
                                                  f"xmodal sessions (*{SUFFIX})")
            if not path:
                return
            if not path.endswith(SUFFIX):
                path += SUFFIX
        try:
            write_session_file(path, session_state(window.session, window.files.measured_path,
                                                   window.view3d.camera_state()))
        except (OSError, ValueError) as exc:
            window.show_error(f"{path}: could not save the session ({exc})")

    def _export(self, what: str, pattern: str, writer, widget: str) -> None:
        window = self.window
        path, _ = QFileDialog.getSaveFileName(window, f"Export {what}", last_folder(window.settings), pattern)
        if path:
            self.export_to(path, writer, widget)

    def export_to(self, path: str | Path, writer, widget: str) -> None:
        """Export ``widget`` to ``path``; a writer that returns a job (a file to write) has it run in a worker."""
        def failed(exc: OSError) -> None:
            self.window.show_error(f"{path}: could not export ({exc.strerror or exc})")
        try:
            job = writer(getattr(self.window, widget), path)
        except OSError as exc:
            failed(exc)
            return
        if callable(job):
            def write(state):
                try:
                    return job(state)
                except OSError as exc:
                    return exc
            self.export_tasks.start(write, what=str(path),
                                    on_done=lambda result: failed(result) if isinstance(result, OSError) else None,
                                    on_error=self.window.show_error)

