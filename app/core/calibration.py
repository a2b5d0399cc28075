"""Calibrating real units against virtual sensors and scoring them on held-out frames.

The protocol behind ``xmodal align``, the calibration view and docs/validation.md:

1. a **score window** of the mocap take (default: all of it);
2. the settings (time offset and every unit's mounting) come from data that is
   not scored: a **fit window** of the same take (the rest of the take is
   scored), a separate **calibration trial** (the whole score window is scored),
   or, by default, **two folds**: the score window is cut in half, the settings
   are fitted on one half and scored on the other, and the other way round; the
   errors of both held-out halves are pooled;
3. per body place present in both recordings, :mod:`app.core.comparison`
   reports θ/φ agreement, the naive baseline, the mounting, the non-rigid
   residual, acceleration correlation and rate-of-turn difference.

Windows are frame slices on the virtual (mocap) time base.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.alignment import estimate_mounting, estimate_time_offset, shift_onto
from app.core.comparison import SensorComparison, summarise, track_errors
from app.core.inertial import InertialRecording


@dataclass(frozen=True)
class Fold:
    """One fit: the frames the settings came from, the frames scored, the offset found (s)."""

    fit: slice | None
    score: slice
    offset_s: float
    offset_score: float


@dataclass(frozen=True)
class RealVsVirtual:
    """Result of :func:`align_recordings`: the folds and the pooled per-sensor agreement.

    ``offset_s``/``offset_score`` are those of the first fold; ``protocol`` says
    in words where the settings came from and what was scored.
    """

    offset_s: float
    offset_score: float
    sensors: list[SensorComparison]
    folds: tuple[Fold, ...] = ()
    protocol: str = ""
    mountings: dict | None = None


def window_frames(window: tuple[float, float] | None, rate: float, n_frames: int) -> slice:
    """Frames ``[start, end)`` of a window given in seconds (None: every frame); clipped to the take."""
    if window is None:
        return slice(0, n_frames)
    start, end = window
    first = max(0, int(round(start * rate)))
    stop = n_frames if not np.isfinite(end) else min(n_frames, int(round(end * rate)))
    if stop - first < 2:
        raise ValueError(f"the window {start:g}:{end:g} s holds fewer than two frames of the "
                         f"{n_frames / rate:.2f} s take")
    return slice(first, stop)


def shared_names(real: InertialRecording, virtual: InertialRecording) -> list[str]:
    """Body places both recordings have, in the virtual recording's order."""
    names = [n for n in virtual.names if n in real.names]
    if not names:
        raise ValueError(f"{real.provenance.source} and {virtual.provenance.source} share no sensor names "
                         f"({list(real.names)} vs {list(virtual.names)}); map device ids to body places")
    return names


def _fit_mountings(real_on: InertialRecording, virtual: InertialRecording, names, fit, with_rates):
    return {n: estimate_mounting(real_on.sensor(n), virtual.sensor(n), with_rates=with_rates, frames=fit)[0]
            for n in names}


def calibrate(real: InertialRecording, virtual: InertialRecording, *, fit: slice | None = None,
              signal_kind: str = "gyr", max_lag_s: float | None = 2.0, with_rates: bool | str = False,
              offset_window: slice | None = None) -> tuple[float, float, dict]:
    """Time offset (s), its correlation score and every shared unit's mounting, fitted on ``fit``
    (the offset on ``offset_window`` if given: a static pose has no rate of turn to match)."""
    names = shared_names(real, virtual)
    real, virtual = real.select(names), virtual.select(names)
    offset = estimate_time_offset(real, virtual, signal_kind=signal_kind, max_lag_s=max_lag_s,
                                  window=offset_window if offset_window is not None else fit)
    on_virtual = shift_onto(real, virtual, offset.offset)
    return offset.offset, offset.score, _fit_mountings(on_virtual, virtual, names, fit, with_rates)


def align_recordings(real: InertialRecording, virtual: InertialRecording, *, score: slice | None = None,
                     fit: slice | None = None, calibration: tuple[InertialRecording, InertialRecording] | None = None,
                     signal_kind: str = "gyr", max_lag_s: float | None = 2.0,
                     with_rates: bool | str = False, offset_window: slice | None = None) -> RealVsVirtual:
    """Offset, mounting and held-out agreement of every body place the two recordings share.

    Parameters
    ----------
    real : InertialRecording
        Measured units, named by body place like ``virtual``'s sensors.
    virtual : InertialRecording
        Virtual sensors of the mocap take (the time reference).
    score : slice, optional
        Frames of ``virtual`` to score (default all).  Without ``fit`` and
        ``calibration`` it is split into two folds.
    fit : slice, optional
        Frames the offset and mountings are fitted on; the scored frames are
        then ``score`` minus ``fit``.
    calibration : (real, virtual) pair, optional
        A separate calibration trial: mountings fitted on all of it; the time
        offset of this take is found on its own score window (rate-of-turn
        magnitudes do not depend on the mounting).
    signal_kind, max_lag_s
        As in :func:`app.core.alignment.estimate_time_offset`.
    with_rates : bool or "agreeing"
        Fit mountings on ĝ and the rates of turn together (see
        :func:`app.core.alignment.estimate_mounting`).
    offset_window : slice, optional
        Frames the time offset is found on instead of the fit window (for a
        static-pose fit window, whose rates of turn are all zero).
    """
    names = shared_names(real, virtual)
    real, virtual = real.select(names), virtual.select(names)
    score = score if score is not None else slice(0, virtual.n_frames)
    frames = range(virtual.n_frames)[score]
    if calibration is not None:
        cal_real, cal_virtual = calibration
        _, _, mountings = calibrate(cal_real, cal_virtual, signal_kind=signal_kind, max_lag_s=max_lag_s,
                                    with_rates=with_rates)
        missing = [n for n in names if n not in mountings]
        if missing:
            raise ValueError(f"the calibration trial has no {', '.join(missing)}")
        offset = estimate_time_offset(real, virtual, signal_kind=signal_kind, max_lag_s=max_lag_s, window=score)
        fold = Fold(None, slice(frames.start, frames.stop), offset.offset, offset.score)
        on_virtual = shift_onto(real, virtual, offset.offset)
        parts = {n: [track_errors(virtual.sensor(n), on_virtual.sensor(n), score=fold.score,
                                  mounting=mountings[n])] for n in names}
        protocol = (f"mountings fitted on the calibration trial {cal_real.provenance.source}; scored on frames "
                    f"{frames.start}-{frames.stop - 1}")
        return _result(names, [fold], parts, protocol, mountings)
    if fit is not None:
        fit_range = range(virtual.n_frames)[fit]
        score_mask = np.zeros(virtual.n_frames, dtype=bool)
        score_mask[score] = True
        score_mask[fit] = False
        if not score_mask.any():
            raise ValueError("the fit window covers the whole score window: nothing is left to score")
        folds = [(slice(fit_range.start, fit_range.stop), score_mask)]
        protocol = (f"offset and mountings fitted on frames {fit_range.start}-{fit_range.stop - 1}; scored on the "
                    f"other {int(score_mask.sum())} frames of {frames.start}-{frames.stop - 1}")
    else:
        middle = frames.start + len(frames) // 2
        first, second = slice(frames.start, middle), slice(middle, frames.stop)
        folds = [(first, second), (second, first)]
        protocol = (f"two folds on frames {frames.start}-{frames.stop - 1}: offset and mountings fitted on one "
                    f"half ({frames.start}-{middle - 1} or {middle}-{frames.stop - 1}), scored on the other; "
                    "both held-out halves pooled")
    done, parts, mountings = [], {n: [] for n in names}, None
    for fit_frames, score_frames in folds:
        offset, quality, fitted = calibrate(real, virtual, fit=fit_frames, signal_kind=signal_kind,
                                            max_lag_s=max_lag_s, with_rates=with_rates,
                                            offset_window=offset_window)
        mountings = mountings or fitted
        on_virtual = shift_onto(real, virtual, offset)
        for n in names:
            parts[n].append(track_errors(virtual.sensor(n), on_virtual.sensor(n), score=score_frames,
                                         mounting=fitted[n]))
        done.append(Fold(fit_frames, score_frames if isinstance(score_frames, slice) else slice(None),
                         offset, quality))
    return _result(names, done, parts, protocol, mountings)


def _result(names, folds, parts, protocol, mountings) -> RealVsVirtual:
    rows = [summarise(n, parts[n]) for n in names]
    return RealVsVirtual(folds[0].offset_s, folds[0].offset_score, rows, tuple(folds), protocol, mountings)
