"""The one mutable state of the window, and the signals views subscribe to.

Views take the session in ``__init__``, connect to its signals and call its
setters; they never call each other.  Every setter emits only when the value
really changes, so a view that sets the frame it is showing causes no echo.

===================  ==========================================================
``motionChanged``    a new document was opened (or closed)
``measuredChanged``  the Xsens overlay was opened, closed or re-shifted
``frameChanged``     the current frame (int, 0-based)
``selectionChanged`` the selected marker/joint label ("" for none)
``sensorChanged``    the sensor the plots show
``offsetChanged``    the overlay's time offset in seconds
``optionChanged``    a view option (name, value), see :data:`DEFAULT_OPTIONS`
===================  ==========================================================
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from app.core.inertial import InertialRecording
from app.state.document import MotionDocument
from app.state.options import DEFAULT_OPTIONS, SPEED_RANGE, checked_option
from app.state.signals import MeasuredOverlay, estimate_offset, overlay_at

__all__ = ["DEFAULT_OPTIONS", "SPEED_RANGE", "Session"]



class Session(QObject):
    """State of one window: the open document, the overlay, frame, selection, options."""

    motionChanged = Signal()
    measuredChanged = Signal()
    frameChanged = Signal(int)
    selectionChanged = Signal(str)
    sensorChanged = Signal(str)
    offsetChanged = Signal(float)
    optionChanged = Signal(str, object)

    def __init__(self, parent: QObject | None = None):
        super().__init__(parent)
        self.document: MotionDocument | None = None
        self.overlay: MeasuredOverlay | None = None
        self.frame = 0
        self.selection = ""
        self.sensor = ""
        self.options = dict(DEFAULT_OPTIONS)

    # -- document and overlay -------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.document.n_frames if self.document else 0

    @property
    def rate(self) -> float:
        return self.document.rate if self.document else 1.0

    @property
    def offset(self) -> float:
        return self.overlay.offset_s if self.overlay else 0.0

    def set_document(self, document: MotionDocument | None) -> None:
        """Show ``document``; the overlay is re-shifted onto it (or dropped if it no longer fits)."""
        real = self.overlay.recording if self.overlay else None
        self.document = document
        self.overlay = None
        self.frame = 0
        self.selection = ""
        names = document.sensor_names if document else ()
        self.sensor = self.sensor if self.sensor in names else (names[0] if names else "")
        self.motionChanged.emit()
        self.frameChanged.emit(0)
        self.selectionChanged.emit("")
        self.sensorChanged.emit(self.sensor)
        if real is not None and document is not None and not document.is_inertial:
            try:
                self.set_measured(real)
            except ValueError:  # the new file shares no sensors with the old overlay: drop it
                self.measuredChanged.emit()
        else:
            self.measuredChanged.emit()

    def set_measured(self, recording: InertialRecording | None, offset_s: float | None = None) -> None:
        """Draw a real recording over the virtual sensors; ``offset_s`` None estimates it.

        Raises
        ------
        ValueError
            If no document is open or the recording shares no sensor with it.
        """
        if recording is None:
            self.overlay = None
        else:
            if self.document is None or self.document.is_inertial:
                raise ValueError("open a mocap file (C3D or ASF/AMC) first; the Xsens recording is drawn over "
                                 "its virtual sensors")
            virtual = self.document.sensors
            if offset_s is None:
                offset_s = estimate_offset(recording, virtual)
            self.overlay = overlay_at(recording, virtual, offset_s)
        self.measuredChanged.emit()
        self.offsetChanged.emit(self.offset)

    def set_offset(self, offset_s: float) -> None:
        """Shift the overlay to ``offset_s`` seconds (no-op without an overlay)."""
        if self.overlay is None or self.document is None or abs(offset_s - self.overlay.offset_s) < 1e-9:
            return
        self.overlay = overlay_at(self.overlay.recording, self.document.sensors, offset_s)
        self.measuredChanged.emit()
        self.offsetChanged.emit(self.offset)

    def estimate_offset(self) -> float:
        """Set the overlay's offset by cross-correlation and return it."""
        if self.overlay is None or self.document is None:
            return 0.0
        self.set_offset(estimate_offset(self.overlay.recording, self.document.sensors))
        return self.offset

    # -- time, selection, options ---------------------------------------------------------------
    def set_frame(self, frame: int) -> None:
        """Go to ``frame``, clamped to the document."""
        frame = int(min(max(int(frame), 0), max(self.n_frames - 1, 0)))
        if frame != self.frame:
            self.frame = frame
            self.frameChanged.emit(frame)

    def set_time(self, seconds: float) -> None:
        """Go to the frame nearest to ``seconds`` from the start."""
        self.set_frame(round(seconds * self.rate))

    def step(self, frames: int) -> None:
        self.set_frame(self.frame + frames)

    def set_selection(self, label: str) -> None:
        """Select a marker/joint by label ("" clears); unknown labels clear."""
        labels = self.document.body.labels if self.document and self.document.body else ()
        label = label if label in labels else ""
        if label != self.selection:
            self.selection = label
            self.selectionChanged.emit(label)

    def set_sensor(self, name: str) -> None:
        if self.document and name in self.document.sensor_names and name != self.sensor:
            self.sensor = name
            self.sensorChanged.emit(name)

    def set_option(self, name: str, value) -> None:
        value = checked_option(name, value)
        if self.options[name] != value:
            self.options[name] = value
            self.optionChanged.emit(name, value)
