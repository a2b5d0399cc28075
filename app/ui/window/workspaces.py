"""Workspaces: one dock arrangement per use of the window (inspect, capture, retrieve), each remembered.

Every dock is registered with the workspaces it belongs to
(:meth:`Workspaces.add_dock`).  Switching saves the current arrangement
(``QMainWindow.saveState``: which docks are shown, where, how large) under the
workspace's name in the settings and restores the target's; a workspace never
seen before shows its own docks and hides the others.  The last workspace is
remembered too.  Switching never resizes the window: docks share the space the
window has.

Where new UI goes: a dock is created by :meth:`MainWindow.add_dock` naming its
workspaces; a large view that should not squeeze the docks (paired playback,
the evaluation) is a document tab beside the 3D view (:meth:`MainWindow.add_document`).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, QSettings, Signal
from PySide6.QtWidgets import QDockWidget, QMainWindow

WORKSPACES = {"inspect": "&Inspect", "capture": "&Capture", "retrieve": "&Retrieve"}
DEFAULT_WORKSPACE = "inspect"
STATE_VERSION = 2  # of the saved dock arrangements; older ones are ignored


class Workspaces(QObject):
    """The named dock arrangements of ``window``; ``changed(name)`` after a switch, ``aboutToSave()``
    before an arrangement is saved (to undo a dock hidden only for a while)."""

    changed = Signal(str)
    aboutToSave = Signal()

    def __init__(self, window: QMainWindow, settings: QSettings):
        super().__init__(window)
        self.window = window
        self.settings = settings
        self.docks: dict[str, tuple[QDockWidget, frozenset[str]]] = {}
        self.current = ""

    def add_dock(self, dock: QDockWidget, workspaces) -> None:
        """Register ``dock`` (with an objectName) as part of ``workspaces`` (names in :data:`WORKSPACES`)."""
        unknown = set(workspaces) - set(WORKSPACES)
        if unknown:
            raise KeyError(f"unknown workspace(s) {sorted(unknown)}; known: {list(WORKSPACES)}")
        if not dock.objectName():
            raise ValueError("a dock needs an objectName to be remembered")
        self.docks[dock.objectName()] = (dock, frozenset(workspaces))

    def docks_of(self, name: str) -> list[QDockWidget]:
        return [dock for dock, spaces in self.docks.values() if name in spaces]

    def _key(self, name: str) -> str:
        return f"workspace/{name}/state"

    def save(self) -> None:
        """Remember the current arrangement under the current workspace's name."""
        if self.current:
            self.aboutToSave.emit()
            self.settings.setValue(self._key(self.current), self.window.saveState(STATE_VERSION))
            self.settings.setValue("workspace/current", self.current)

    def switch(self, name: str) -> None:
        """Save the current arrangement and show workspace ``name`` (its saved arrangement, else its docks)."""
        if name not in WORKSPACES:
            raise KeyError(f"unknown workspace {name!r}; known: {list(WORKSPACES)}")
        if name == self.current:
            return
        self.save()
        self.current = name
        state = self.settings.value(self._key(name))
        if state is None or not self.window.restoreState(state, STATE_VERSION):
            for dock, spaces in self.docks.values():
                dock.setVisible(name in spaces)
        # a dock of this workspace closed by hand stays closed; raised last to first, so of docks tabbed
        # together the one registered first (the plots before the calibration view) is in front
        for dock in reversed(self.docks_of(name)):
            if dock.isVisible():
                dock.raise_()
        self.settings.setValue("workspace/current", name)
        self.changed.emit(name)

    def restore_last(self) -> None:
        """Show the workspace used last (the default one the first time)."""
        name = self.settings.value("workspace/current", DEFAULT_WORKSPACE)
        self.switch(name if name in WORKSPACES else DEFAULT_WORKSPACE)
