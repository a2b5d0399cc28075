"""Where the roll error of the Neura walk comes from: segment axes, a second unit, the units' own filter.

Three measurements on the walking window, all with the two-fold protocol of
:mod:`app.core.calibration` (time offset and mountings fitted on one half,
the other half scored):

* :func:`roll_axis_candidates` -- which Vicon axis a leg unit's left-right
  axis (its y, the axis roll φ is the inclination of) should follow: the
  thigh's, the shank's or the foot's.  The choice is made on
  the **fit halves** (lowest in-sample RMS Δφ, the mounting fitted there);
  the held-out numbers are shown beside it but choose nothing.
* :func:`same_shank_floor` -- real against real: the two MTw units strapped to
  one shank (LowLeg2 ``*_lower_leg`` and LowLeg ``*_ankle``), one clock, so
  only the mounting between them is fitted: how well two units on one segment
  agree, a floor for any unit-vs-mocap figure.
* :func:`gyro_refused` -- a unit's orientation with its content above a
  cut-off re-derived from its own gyro (the low frequencies kept from the
  unit's filter): if the unit's tilt estimate mixed lateral acceleration into
  ĝ at the stride frequency, this would move it towards the mocap.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.alignment import estimate_mounting, estimate_time_offset, shift_onto
from app.core.comparison import track_errors
from app.core.inertial import InertialRecording, SensorTrack
from app.core.placements import AxisRule, PlacementSet

LEGS = ("left_upper_leg", "right_upper_leg", "left_lower_leg", "right_lower_leg", "left_ankle", "right_ankle")
#: y axis tips of the Vicon segments (pseudo-points) and the joint point each is drawn from, per side
SEGMENT_Y = {"thigh": ("{s}FEO", "q{s}THY"), "shank": ("{s}TIO", "q{s}SKY"), "foot": ("{s}TOE", "q{s}FTY")}


def own_segment(name: str) -> str:
    """The Vicon segment a leg unit sits on."""
    return "thigh" if "upper" in name else "shank"


def _folds(window: slice) -> list[tuple[slice, slice]]:
    middle = window.start + (window.stop - window.start) // 2
    first, second = slice(window.start, middle), slice(middle, window.stop)
    return [(first, second), (second, first)]


def _rms(x) -> float:
    return float(np.sqrt(np.nanmean(np.square(x))))


def with_leg_y(placements: PlacementSet, segment: str) -> PlacementSet:
    """``placements`` with every thigh and shank unit's y axis along Vicon ``segment``'s y axis
    (``"thigh"``, ``"shank"`` or ``"foot"``; the other sensors as they are)."""
    sensors = []
    for p in placements.sensors:
        if p.name in LEGS:
            side = "L" if p.name.startswith("left") else "R"
            start, end = (t.format(s=side) for t in SEGMENT_Y[segment])
            p = replace(p, secondary=AxisRule("y", (start,), (end,)))
        sensors.append(p)
    return replace(placements, sensors=tuple(sensors))


def _errors(real: InertialRecording, virtual: InertialRecording, name: str, fit: slice, score: slice,
            offset: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Δθ held out, Δφ held out, Δφ in-sample on the fit half) in degrees."""
    on = shift_onto(real.select([name]), virtual.select([name]), offset).sensor(name)
    mounting, _ = estimate_mounting(on, virtual.sensor(name), frames=fit)
    held = track_errors(virtual.sensor(name), on, score=score, mounting=mounting)
    inside = track_errors(virtual.sensor(name), on, score=fit, mounting=mounting)
    return held.pitch_deg, held.roll_deg, inside.roll_deg


def roll_axis_candidates(real: InertialRecording, motion, placements: PlacementSet, window: slice,
                         segments=tuple(SEGMENT_Y)) -> list[dict]:
    """Per leg unit and candidate y axis: in-sample RMS Δφ on each fit half, held-out RMS Δθ/Δφ.

    Parameters
    ----------
    real : InertialRecording
        The units, named by body place.
    motion : MarkerMotion
        The Vicon take (joint centres and segment-axis pseudo-points).
    placements : PlacementSet
        The placements the candidates are derived from (:func:`with_leg_y`).
    window : slice
        Frames of the take to split into two folds.

    Returns
    -------
    list of dict
        ``{"sensor", "segment", "fit_roll": (fold 1, fold 2), "pitch", "roll", "chosen"}``.  The rule,
        applied without the scored frames: the candidate with the lowest in-sample RMS Δφ on both fit
        halves is ``chosen``; where the two halves pick different ones, the unit's own segment is.
    """
    from app.io.loader import sensors_of

    shipped = sensors_of(motion, placements)
    offsets = [estimate_time_offset(real, shipped, signal_kind="gyr", max_lag_s=2.0, window=fit).offset
               for fit, _ in _folds(window)]
    rows = []
    for segment in segments:
        virtual = sensors_of(motion, with_leg_y(placements, segment))
        for name in LEGS:
            if name not in real.names or name not in virtual.names:
                continue
            parts = [_errors(real, virtual, name, fit, score, off)
                     for (fit, score), off in zip(_folds(window), offsets)]
            rows.append({"sensor": name, "segment": segment, "fit_roll": tuple(_rms(p[2]) for p in parts),
                         "pitch": _rms(np.concatenate([p[0] for p in parts])),
                         "roll": _rms(np.concatenate([p[1] for p in parts]))})
    for name in LEGS:
        mine = [r for r in rows if r["sensor"] == name]
        winners = {min(mine, key=lambda r: r["fit_roll"][k])["segment"] for k in range(2)} if mine else set()
        pick = winners.pop() if len(winners) == 1 else own_segment(name)
        for r in mine:
            r["chosen"] = r["segment"] == pick
    return rows


def same_shank_floor(real: InertialRecording, window: slice,
                     pairs=(("left_lower_leg", "left_ankle"), ("right_lower_leg", "right_ankle"))) -> list[dict]:
    """Two real units on one shank against each other, held out (two folds on ``window``, frames of
    ``real``'s own clock; the mounting between them fitted on the fit half)."""
    rows = []
    for upper, lower in pairs:
        a, b = real.sensor(upper), real.sensor(lower)
        parts = []
        for fit, score in _folds(window):
            mounting, _ = estimate_mounting(b, a, frames=fit)
            parts.append(track_errors(a, b, score=score, mounting=mounting))
        rows.append({"pair": f"{upper} / {lower}", "pitch": _rms(np.concatenate([p.pitch_deg for p in parts])),
                     "roll": _rms(np.concatenate([p.roll_deg for p in parts]))})
    return rows


def gyro_refused(track: SensorTrack, rate: float, cutoff_hz: float) -> SensorTrack:
    """``track`` with its orientation above ``cutoff_hz`` taken from its own gyro.

    The gyro is integrated (body rates, midpoint rule) into ``G(t)``; the unit's
    orientation is ``Q(t) = C(t) G(t)`` with a drift term ``C`` that a perfect
    filter would keep slowly varying.  ``C`` is low-passed (rotation vectors
    about its mean, 2nd-order Butterworth, zero phase) and recombined.
    """
    from scipy.signal import butter, filtfilt

    q = Rotation.from_quat(track.quat, scalar_first=True)
    steps = Rotation.from_rotvec(0.5 * (track.gyr[1:] + track.gyr[:-1]) / rate)
    integrated = [Rotation.identity()]
    for step in steps:  # a cumulative product: 10^3 small rotations, fast enough in Python
        integrated.append(integrated[-1] * step)
    g = Rotation.concatenate(integrated)
    drift = q * g.inv()
    mean = drift.mean()
    b, a = butter(2, cutoff_hz / (rate / 2))
    smooth = filtfilt(b, a, (mean.inv() * drift).as_rotvec(), axis=0)
    return replace(track, quat=((mean * Rotation.from_rotvec(smooth)) * g).as_quat(scalar_first=True))


def refused_errors(real: InertialRecording, virtual: InertialRecording, window: slice, name: str = "hip",
                   cutoffs=(0.05, 0.2, 0.5, 1.0)) -> list[dict]:
    """Held-out RMS Δθ/Δφ of one unit with its orientation as recorded and re-fused at each cut-off."""
    offsets = [estimate_time_offset(real, virtual, signal_kind="gyr", max_lag_s=2.0, window=fit).offset
               for fit, _ in _folds(window)]
    rows = []
    for cutoff in (None, *cutoffs):
        track = real.sensor(name) if cutoff is None else gyro_refused(real.sensor(name), real.rate, cutoff)
        one = InertialRecording(sensors=(track,), rate=real.rate, provenance=real.provenance)
        parts = [_errors(one, virtual, name, fit, score, off) for (fit, score), off in zip(_folds(window), offsets)]
        rows.append({"cutoff_hz": cutoff, "pitch": _rms(np.concatenate([p[0] for p in parts])),
                     "roll": _rms(np.concatenate([p[1] for p in parts]))})
    return rows


def axis_table(rows: list[dict]) -> list[str]:
    """Markdown: one line per leg unit, one column per candidate y axis (fit halves → held out)."""
    segments = list(dict.fromkeys(r["segment"] for r in rows))
    heads = " | ".join(f"{s}'s y: Δφ fit halves → held out Δθ / Δφ (°)" for s in segments)
    lines = [f"| unit | {heads} |",
             "|---|" + "---|" * len(segments)]
    for name in dict.fromkeys(r["sensor"] for r in rows):
        cells = []
        for s in segments:
            r = next(r for r in rows if r["sensor"] == name and r["segment"] == s)
            text = f"{r['fit_roll'][0]:.2f}, {r['fit_roll'][1]:.2f} → {r['pitch']:.2f} / {r['roll']:.2f}"
            cells.append(f"**{text}**" if r["chosen"] else text)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def floor_table(rows: list[dict]) -> list[str]:
    """Markdown: real-vs-real held-out RMS Δθ/Δφ of the units sharing a shank."""
    return ["| units on one shank | RMS Δθ (°) | RMS Δφ (°) |", "|---|---|---|",
            *(f"| {r['pair']} | {r['pitch']:.2f} | {r['roll']:.2f} |" for r in rows)]


def refused_table(rows: list[dict]) -> list[str]:
    """Markdown: held-out RMS Δθ/Δφ of a unit as recorded and re-fused with its gyro."""
    lines = ["| orientation of the unit | RMS Δθ (°) | RMS Δφ (°) |", "|---|---|---|"]
    for r in rows:
        what = "as recorded" if r["cutoff_hz"] is None else f"from its gyro above {r['cutoff_hz']:g} Hz"
        lines.append(f"| {what} | {r['pitch']:.2f} | {r['roll']:.2f} |")
    return lines
