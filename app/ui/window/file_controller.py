"""Opening files into the session: from dialogs, drops, recent files and session files.

Loads run in :class:`~app.ui.workers.file_loader.FileLoader`; results are applied here, on
the GUI thread.  An Xsens recording opened while a mocap file is shown becomes
its overlay ("opened beside"; resampled, offset-estimated and turned into plotted
signals in the loader's worker, not on the GUI thread); the overlay may arrive before its mocap file, in
which case it waits.  Every failure becomes ``error(message)``, which the window
shows as a dialog; nothing here raises into Qt.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, Signal

from app.core.inertial import InertialRecording
from app.state.document import MotionDocument
from app.state.reconstruction_result import result_overlay
from app.state.signals import MeasuredOverlay, prepare_overlay
from app.ui.session import Session
from app.ui.settings import add_recent, set_last_folder
from app.ui.workers.file_loader import MEASURED, PRIMARY, FileLoader


class FileController(QObject):
    """Routes load results into the session; ``error(str)`` for the window to show."""

    error = Signal(str)
    recentChanged = Signal(list)
    idle = Signal()  # no load is running and nothing is pending
    loading = Signal(str)  # a load of this path started (the window shows it with a busy bar)
    opened = Signal(str)  # this path is now the shown file (the window brings the 3D view to the front)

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
        self._as_document = False  # the latest primary load replaces the shown file even if it is inertial
        #: called with (path, recording, offset or None) when Xsens units named by device id are opened
        #: beside a take whose sensors have body-place names (app.ui.calibration asks for the places)
        self.places_needed = None

    def open(self, path: str | Path, as_document: bool = False) -> None:
        """Open ``path`` as the shown file; an Xsens recording opened while a mocap file is shown becomes
        that file's overlay unless ``as_document`` (then it replaces the mocap file, overlay and all)."""
        self._primary_loading = True
        self._as_document = bool(as_document)
        self.loading.emit(str(path))
        self.loader.load(path, PRIMARY, prepare=partial(_beside, None if as_document else self._virtual(), None))

    def open_at(self, path: str | Path, seconds: float) -> None:
        """Open ``path`` as the shown file and go to ``seconds`` once shown (an excerpt of a long take)."""
        self._pending_state = {"time_s": float(seconds)}
        self.open(path, as_document=True)

    def open_measured(self, path: str | Path, offset_s: float | None = None) -> None:
        """Open an Xsens recording to draw over the mocap file's virtual sensors."""
        self._measured_offset = offset_s
        self.loading.emit(str(path))
        self.loader.load(path, MEASURED, prepare=partial(_beside, self._virtual(), offset_s))

    def _virtual(self) -> InertialRecording | None:
        """The virtual sensors of the shown mocap file (what a recording opened now is drawn over)."""
        doc = self.session.document
        return doc.sensors if doc is not None and not doc.is_inertial else None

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
        result, prepared = result  # what was read, and the overlay prepared beside it (see _beside)
        try:
            if role == PRIMARY:
                self._apply_document(path, result, prepared)
            else:
                recording = result if isinstance(result, InertialRecording) else None
                if recording is None:
                    self.error.emit(f"{path}: this is a {type(result).__name__}, not an Xsens recording; "
                                    "open it with File ▸ Open instead")
                    return
                self._apply_measured(path, recording, self._measured_offset, prepared)
        except ValueError as exc:  # e.g. the overlay shares no sensor with the mocap file
            self.error.emit(f"{path}: {exc}")
        else:
            self._remember(path)

    def _apply_document(self, path: str, document: MotionDocument, prepared=None) -> None:
        shown = self.session.document
        if document.is_inertial and shown is not None and not shown.is_inertial and not self._as_document:
            self._apply_measured(path, document.motion, None, prepared)
            return
        self.session.set_document(document)  # drops the overlay of the file it replaces
        self.measured_path = None
        self.opened.emit(path)
        if prepared is not None and not document.is_inertial:  # a reconstruction result: its recording over it
            overlay, _virtual, problem = prepared
            if problem is not None:
                self.error.emit(problem)  # the body is shown all the same
            else:
                self.apply_measured(str(overlay.recording.provenance.source), overlay.recording, 0.0, prepared)
        if self._pending_measured is not None:
            pending, self._pending_measured = self._pending_measured, None
            self._apply_measured(*pending)
        self._apply_pending_state()

    def _apply_measured(self, path: str, recording: InertialRecording, offset_s: float | None,
                        prepared: tuple | None = None) -> None:
        shown = self.session.document
        if self._primary_loading:  # its mocap file is still being read: apply once it is shown
            self._pending_measured = (path, recording, offset_s)
            return
        if shown is None or shown.is_inertial:
            raise ValueError("an Xsens recording is drawn beside a mocap file; open a C3D or AMC file first")
        if self.places_needed is not None and shown.sensors is not None \
                and not set(recording.names) & set(shown.sensor_names):
            self.places_needed(path, recording, offset_s)  # the overlay prepared in the worker failed: no names
            return
        self.apply_measured(path, recording, offset_s, prepared)

    def apply_measured(self, path: str, recording: InertialRecording, offset_s: float | None,
                       prepared: tuple | None = None) -> None:
        """Draw ``recording`` (named by body place) over the shown take.

        ``prepared`` is ``(overlay, virtual, problem)`` from the loader's worker (see :func:`_beside`); it is
        used when it was computed over the sensors still shown, else the overlay is computed here.
        """
        shown = self.session.document
        overlay, virtual, problem = prepared if prepared is not None else (None, None, None)
        current = shown is not None and virtual is not None and virtual is shown.sensors
        if current and problem is not None:
            raise ValueError(problem)
        if current and overlay is not None:
            self.session.set_overlay(overlay, virtual)  # computed in the loader's worker
        else:  # the shown file changed while it loaded, a session restore, or renamed units: compute it now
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
        if "time_s" in state:
            self.session.set_time(state["time_s"])
        else:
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


def _beside(virtual: InertialRecording | None, offset_s: float | None, result):
    """Worker side of opening a recording beside a mocap file: ``(result, (overlay, virtual, problem))``.

    ``result`` is what the loader read (a motion, or a document for a primary load); when it is an Xsens
    recording and a mocap file was shown (``virtual``), its overlay is prepared here, off the GUI thread.
    """
    if isinstance(result, MotionDocument) and not result.is_inertial:
        return result, result_overlay(result)  # None unless it is a reconstruction result
    recording = result.motion if isinstance(result, MotionDocument) and result.is_inertial else result
    if virtual is None or not isinstance(recording, InertialRecording):
        return result, None
    try:
        overlay: MeasuredOverlay | None = prepare_overlay(recording, virtual, offset_s)
    except ValueError as exc:
        return result, (None, virtual, str(exc))
    return result, (overlay, virtual, None)
