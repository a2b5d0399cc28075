"""The measured units' frames on a take: a real recording's orientations drawn at the virtual sensors' places.

When a recording is drawn over a take (:class:`~app.state.signals.MeasuredOverlay`),
its units' orientations, on the take's time base, are drawn as triads at the
origins of the take's virtual sensors of the same name, so one sees where the
real units point against where the take's bones put them.  Pure numpy.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from app.core.alignment import shift_onto
from app.core.inertial import InertialRecording
from app.state.document import triads_of
from app.state.signals import MeasuredOverlay, shared_names


def measured_triads(overlay: MeasuredOverlay, virtual: InertialRecording) -> tuple[tuple[str, ...], np.ndarray]:
    """Names and (T, S, 4, 3) triads (origin, then the x, y, z axis ends, metres) of the measured units.

    ``T`` is the virtual recording's frame count; frames outside the measured recording are NaN.
    """
    names = tuple(shared_names(overlay.recording, virtual))
    shifted = shift_onto(overlay.recording.select(names), virtual, overlay.offset_s)
    tracks = tuple(replace(virtual.sensor(n), quat=shifted.sensor(n).quat) for n in names)
    return names, triads_of(InertialRecording(sensors=tracks, rate=virtual.rate, provenance=virtual.provenance))
