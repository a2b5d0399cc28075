"""Opening what ``xmodal reconstruct`` wrote: the body, with the recording it came from drawn over it.

A result (``OUT.amc`` + ``OUT.asf``, ``OUT.bvh``, ``OUT.c3d``, or their folder)
carries ``OUT.reconstruction.json`` (:mod:`app.io.reconstruction_output`).  The
window opens its AMC (:func:`document_path`: the BVH and the folder lead there
too) and draws the measured units over it the way it draws an Xsens recording
opened beside a mocap take (:func:`result_overlay`): the measured curves
dashed over the reconstructed body's virtual-sensor curves in the plots, and
the measured units' frames on the body in the 3D view
(:func:`app.state.measured_units.measured_triads`).  The reconstruction is
frame for frame with its input at the knowledge base's rate, so the offset is 0.
Pure numpy and file reading, no Qt: run in the loader's worker.
"""

from __future__ import annotations

from pathlib import Path

from app.io.reconstruction_output import ResultSource, result_source
from app.state.signals import MeasuredOverlay, prepare_overlay


def document_path(path: str | Path) -> Path:
    """The file the window opens for ``path``: a result's AMC, else ``path`` itself."""
    source = result_source(path)
    return Path(source.motion) if source is not None else Path(path)


def result_overlay(document, source: ResultSource | None = None) -> tuple | None:
    """``(overlay, virtual, problem)`` of a result document (None for any other document).

    ``problem`` is the one line that says why the recording cannot be drawn (moved, unreadable, no unit in
    common); the body still opens.
    """
    from app.io.errors import MotionFileError
    from app.io.reconstruction_library import recording_of
    from app.io.xsens.trial import load_device_mapping

    source = source or result_source(document.path)
    if source is None or document.sensors is None:
        return None
    try:
        mapping = load_device_mapping(source.mapping) if source.mapping else None
        recording, _ = recording_of(source.recording, source.rate, mapping, source.recording_skeleton)
        overlay: MeasuredOverlay = prepare_overlay(recording, document.sensors, 0.0)
    except (MotionFileError, ValueError, OSError) as exc:
        named = str(exc) if isinstance(exc, MotionFileError) else f"{source.recording}: {exc}"  # names the file
        return None, document.sensors, f"the recording of this reconstruction is not drawn over it: {named}"
    return overlay, document.sensors, None
