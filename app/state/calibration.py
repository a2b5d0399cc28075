"""Qt-free work behind the window's sensor placements, device places and calibration view.

* :func:`placement_choices` -- the built-in placement sets for an opened file and
  what each lacks, for the *Sensor placements…* dialog;
* :func:`propose_places` -- device id -> body place for Xsens units opened beside
  a take (:func:`app.core.device_matching.propose_mapping`), and the ids that
  duplicate another unit;
* :func:`stillest_window` -- a static pose: the second with the least rate of turn;
* :func:`calibrate_overlay` -- the calibration view's numbers: the same protocol
  and tables as ``xmodal align`` (:func:`app.core.calibration.align_recordings`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.calibration import RealVsVirtual, align_recordings, window_frames
from app.core.inertial import InertialRecording
from app.core.placements import PlacementSet

FOLDS, FIT_WINDOW, STATIC_POSE, CALIBRATION_TRIAL = "folds", "window", "static", "trial"


def placement_choices(motion) -> list[tuple[PlacementSet, tuple[str, ...]]]:
    """Each built-in placement set that suits ``motion``'s kind, with the markers it lacks (empty: it fits)."""
    from app.core.skeleton import SkeletonMotion
    from app.io.placement_choice import builtin_marker_sets
    from app.io.placements import builtin_placements
    if isinstance(motion, SkeletonMotion):
        return [(builtin_placements("bones"), ())]
    labels = getattr(motion, "labels", ())
    return [(p, p.missing_markers(labels)) for p in builtin_marker_sets()]


@dataclass(frozen=True)
class PlacesProposal:
    """Proposed places (device -> place), the match cost per device and devices that duplicate another."""

    places: dict
    costs: dict
    duplicates: dict


def propose_places(real: InertialRecording, virtual: InertialRecording) -> PlacesProposal:
    """Best one-to-one places for ``real``'s units among ``virtual``'s sensors (slow: run off the GUI thread)."""
    from app.core.device_matching import duplicate_units, propose_mapping
    proposed = propose_mapping(real, virtual)
    return PlacesProposal({m.device: m.place for m in proposed}, {m.device: m.cost for m in proposed},
                          duplicate_units(real))


def stillest_window(virtual: InertialRecording, seconds: float = 1.0) -> tuple[float, float]:
    """(start, end) in seconds of the stretch with the least summed rate of turn: a static pose."""
    n = max(2, int(round(seconds * virtual.rate)))
    total = np.zeros(virtual.n_frames)
    for track in virtual.sensors:
        total += np.nan_to_num(np.linalg.norm(track.gyr, axis=1), nan=1e3)
    if virtual.n_frames <= n:
        return 0.0, virtual.n_frames / virtual.rate
    window_sums = np.convolve(total, np.ones(n), mode="valid")
    start = int(np.argmin(window_sums))
    return start / virtual.rate, (start + n) / virtual.rate


def calibrate_overlay(real: InertialRecording, virtual: InertialRecording, *, mode: str = FOLDS,
                      score_s: tuple[float, float] | None = None, fit_s: tuple[float, float] | None = None,
                      calibration: tuple[InertialRecording, InertialRecording] | None = None,
                      with_rates: bool | str = False) -> RealVsVirtual:
    """The calibration view's result for one fit choice.

    Parameters
    ----------
    real, virtual : InertialRecording
        The overlay (named by body place) and the document's virtual sensors.
    mode : {"folds", "window", "static", "trial"}
        Two folds of the score window; a fit window ``fit_s``; the stillest
        second of the take; or the ``calibration`` pair.
    score_s, fit_s : (start, end) seconds, optional
    """
    score = window_frames(score_s, virtual.rate, virtual.n_frames)
    fit = None
    if mode == STATIC_POSE:
        fit_s = stillest_window(virtual)
    if mode in (FIT_WINDOW, STATIC_POSE):
        if fit_s is None:
            raise ValueError("choose a fit window first")
        fit = window_frames(fit_s, virtual.rate, virtual.n_frames)
    if mode == CALIBRATION_TRIAL and calibration is None:
        raise ValueError("open a calibration trial first (Xsens exports and the mocap take of a static pose)")
    return align_recordings(real, virtual, score=score, fit=fit,
                            calibration=calibration if mode == CALIBRATION_TRIAL else None, with_rates=with_rates,
                            offset_window=score if mode == STATIC_POSE else None)
