"""The shown document of the window, its overlay, frame, selection and options, and their events.

Views take the session in ``__init__``, listen to it and call its setters; they
never call each other.  Every setter notifies only when the value really
changes, so a view that sets the frame it is showing causes no echo.

The session is a model like those of :mod:`app.state`: a setter calls
:meth:`~app.state.observable.Observable.notify` (the one event mechanism, see
docs/architecture.md "Models and events"), and the Qt signals below are a thin
adapter over those events (the first subscriber), kept for the many views that
connect to them.

=============  ===================  =====================================================
event          Qt signal            value
=============  ===================  =====================================================
``motion``     ``motionChanged``    None: a new document was opened (or closed)
``measured``   ``measuredChanged``  None: the Xsens overlay was opened, closed or re-shifted
``frame``      ``frameChanged``     the current frame (int, 0-based)
``selection``  ``selectionChanged`` the selected marker/joint label ("" for none)
``sensor``     ``sensorChanged``    the sensor the plots show
``offset``     ``offsetChanged``    the overlay's time offset in seconds
``option``     ``optionChanged``    ``(name, value)`` of a view option, see :data:`DEFAULT_OPTIONS`
=============  ===================  =====================================================
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from app.core.inertial import InertialRecording
from app.state.document import MotionDocument
from app.state.observable import Observable
from app.state.options import DEFAULT_OPTIONS, SPEED_RANGE, checked_option
from app.state.signals import MeasuredOverlay, estimate_offset, overlay_at, prepare_overlay

__all__ = ["DEFAULT_OPTIONS", "SPEED_RANGE", "Session"]



class Session(QObject, Observable):
    """State of one window: the open document, the overlay, frame, selection, options."""

    motionChanged = Signal()
    measuredChanged = Signal()
    frameChanged = Signal(int)
    selectionChanged = Signal(str)
    sensorChanged = Signal(str)
    offsetChanged = Signal(float)
    optionChanged = Signal(str, object)

    def __init__(self, parent: QObject | None = None):
        QObject.__init__(self, parent)
        Observable.__init__(self)
        self.subscribe(self._signal)  # first: Qt connections see an event before other listeners
        self.document: MotionDocument | None = None
        self.overlay: MeasuredOverlay | None = None
        self.frame = 0
        self.selection = ""
        self.sensor = ""
        self.options = dict(DEFAULT_OPTIONS)

    def _signal(self, event: str, value) -> None:
        """The Qt adapter: re-emit ``event`` as its signal."""
        if event == "option":
            self.optionChanged.emit(*value)
        elif event in ("motion", "measured"):
            getattr(self, f"{event}Changed").emit()
        else:
            getattr(self, f"{event}Changed").emit(value)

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
        """Show ``document``.  An overlay is dropped: it was drawn over the file it was opened beside, and on
        another file its estimated offset would be meaningless (open it again beside the new file)."""
        self.document = document
        self.overlay = None
        self.frame = 0
        self.selection = ""
        names = document.sensor_names if document else ()
        self.sensor = self.sensor if self.sensor in names else (names[0] if names else "")
        self.notify("motion")
        self.notify("frame", 0)
        self.notify("selection", "")
        self.notify("sensor", self.sensor)
        self.notify("measured")
        self.notify("offset", 0.0)

    def set_measured(self, recording: InertialRecording | None, offset_s: float | None = None) -> None:
        """Draw a real recording over the virtual sensors; ``offset_s`` None estimates it.

        This computes the overlay here (on the caller's thread); the window prepares it in a worker
        instead (:func:`~app.state.signals.prepare_overlay`) and hands it to :meth:`set_overlay`.

        Raises
        ------
        ValueError
            If no document is open or the recording shares no sensor with it.
        """
        if recording is None:
            self.set_overlay(None)
            return
        self._check_mocap()
        self.set_overlay(prepare_overlay(recording, self.document.sensors, offset_s), self.document.sensors)

    def set_overlay(self, overlay: MeasuredOverlay | None, virtual: InertialRecording | None = None) -> None:
        """Show an overlay computed beforehand over ``virtual`` (which must be the open document's sensors).

        Raises
        ------
        ValueError
            If no mocap document is open, or ``virtual`` is not its virtual sensors (it changed meanwhile).
        """
        if overlay is not None:
            self._check_mocap()
            if virtual is not self.document.sensors:
                raise ValueError("the overlay was computed for another file; open the recording again")
        self.overlay = overlay
        self.notify("measured")
        self.notify("offset", self.offset)

    def _check_mocap(self) -> None:
        if self.document is None or self.document.is_inertial:
            raise ValueError("open a mocap file (C3D or ASF/AMC) first; the Xsens recording is drawn over "
                             "its virtual sensors")
        if self.document.sensors is None:
            # a marker file no placements fit: its markers are drawn, but there is nothing to overlay onto
            raise ValueError(f"{self.document.notice}; choose Calibration ▸ Sensor placements… first")

    def set_offset(self, offset_s: float) -> None:
        """Shift the overlay to ``offset_s`` seconds (no-op without an overlay)."""
        if self.overlay is None or self.document is None or abs(offset_s - self.overlay.offset_s) < 1e-9:
            return
        self.overlay = overlay_at(self.overlay.recording, self.document.sensors, offset_s)
        self.notify("measured")
        self.notify("offset", self.offset)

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
            self.notify("frame", frame)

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
            self.notify("selection", label)

    def set_sensor(self, name: str) -> None:
        if self.document and name in self.document.sensor_names and name != self.sensor:
            self.sensor = name
            self.notify("sensor", name)

    def set_option(self, name: str, value) -> None:
        value = checked_option(name, value)
        if self.options[name] != value:
            self.options[name] = value
            self.notify("option", (name, value))
