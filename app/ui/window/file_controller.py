"""Opening files into the session: from dialogs, drops, recent files and session files.

Loads run in :class:`~app.ui.workers.file_loader.FileLoader`; results are applied here, on
the GUI thread.  An Xsens recording opened while a mocap file is shown becomes
its overlay ("opened beside"); the overlay may arrive before its mocap file, in
which case it waits.  Every failure becomes ``error(message)``, which the window
shows as a dialog; nothing here raises into Qt.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, QSettings, Signal

from app.core.inertial import InertialRecording
from app.state.document import MotionDocument
from app.ui.workers.file_loader import MEASURED, PRIMARY, FileLoader
from app.ui.session import Session
from app.ui.settings import add_recent, set_last_folder


class FileController(QObject):
    """Routes load results into the session; ``error(str)`` for the window to show."""

    error = Signal(str)
    recentChanged = Signal(list)
    idle = Signal()  # no load is running and nothing is pending

    def __init__(self, session: Session, settings: QSettings, parent: QObject | None = None):
        super().__init__(parent)
        self.session = session
        self.settings = settings
        self.loader = FileLoader(self)
        self.loader.loaded.connect(self._on_loader_loaded)
        self.loader.failed.connect(self._on_loader_failed)
        self.loader.busyChanged.connect(lambda busy: None if busy else self.idle.emit())
        self.measured_path: str | None = None
        self._pending_measured: tuple[str, InertialRecording, float | None] | None = None
        self._pending_state: dict | None = None
        self._measured_offset: float | None = None
        self._primary_loading = False

    def open(self, path: str | Path) -> None:
        """Open ``path`` as the shown file (an Xsens recording beside a mocap file becomes its overlay)."""
        self._primary_loading = True
        self.loader.load(path, PRIMARY)

    def open_measured(self, path: str | Path, offset_s: float | None = None) -> None:
        """Open an Xsens recording to draw over the mocap file's virtual sensors."""
        self._measured_offset = offset_s
        self.loader.load(path, MEASURED)

    def restore(self, state: dict) -> None:
        """Open what a session file names, then apply its frame, sensor, selection and offset."""
        self._pending_state = state
        self.open(state["primary"])
        if state.get("measured"):
            self.open_measured(state["measured"], state.get("offset_s"))

    def shutdown(self) -> None:
        self.loader.shutdown()

    # -- results -------------------------------------------------------------------------------
    def _remember(self, path: str) -> None:
        set_last_folder(self.settings, path)
        self.recentChanged.emit(add_recent(self.settings, path))

    def _on_loader_loaded(self, role: str, path: str, result) -> None:
        if role == PRIMARY:
            self._primary_loading = False
        try:
            if role == PRIMARY:
                self._apply_document(path, result)
            else:
                recording = result if isinstance(result, InertialRecording) else None
                if recording is None:
                    self.error.emit(f"{path}: this is a {type(result).__name__}, not an Xsens recording; "
                                    "open it with File ▸ Open instead")
                    return
                self._apply_measured(path, recording, self._measured_offset)
        except ValueError as exc:  # e.g. the overlay shares no sensor with the mocap file
            self.error.emit(f"{path}: {exc}")
        else:
            self._remember(path)

    def _apply_document(self, path: str, document: MotionDocument) -> None:
        shown = self.session.document
        if document.is_inertial and shown is not None and not shown.is_inertial:
            self._apply_measured(path, document.motion, None)
            return
        self.session.set_document(document)
        if self._pending_measured is not None:
            pending, self._pending_measured = self._pending_measured, None
            self._apply_measured(*pending)
        self._apply_pending_state()

    def _apply_measured(self, path: str, recording: InertialRecording, offset_s: float | None) -> None:
        shown = self.session.document
        if self._primary_loading:  # its mocap file is still being read: apply once it is shown
            self._pending_measured = (path, recording, offset_s)
            return
        if shown is None or shown.is_inertial:
            raise ValueError("an Xsens recording is drawn beside a mocap file; open a C3D or AMC file first")
        self.session.set_measured(recording, offset_s)
        self.measured_path = path
        self._apply_pending_state()

    def _apply_pending_state(self) -> None:
        state = self._pending_state
        if state is None or (state.get("measured") and self.session.overlay is None):
            return
        self._pending_state = None
        if state.get("sensor"):
            self.session.set_sensor(state["sensor"])
        self.session.set_frame(int(state.get("frame", 0)))
        self.session.set_selection(state.get("selection", ""))
        for name, value in (state.get("options") or {}).items():
            self.session.set_option(name, value)

    def _on_loader_failed(self, role: str, path: str, message: str) -> None:
        if role == MEASURED:
            self._pending_measured = None
        else:
            self._primary_loading = False
        self._pending_state = None
        self.error.emit(message)
