"""Which real unit sits on which body place: proposed by matching units to virtual sensors.

When Xsens exports named by device id are opened beside a mocap take, each unit
is compared with each virtual sensor by signals that do not depend on how the
unit is strapped on:

* the correlation of the rate-of-turn magnitudes ``|ω|`` (after the common
  time offset, found on the summed magnitudes of all units and all virtual
  sensors),
* the correlation of the acceleration magnitudes ``|a|`` (which tells units on
  one segment at different heights apart),
* how well one constant rotation maps the unit's ĝ onto the virtual one (RMS
  angle left after the least-squares mounting, in radians).

The cost of a pair is ``(1 - r_ω) + (1 - r_a) + ĝ residual``; the best
one-to-one assignment is :func:`scipy.optimize.linear_sum_assignment`.  Units
left over (more units than places) get no place.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from app.core.alignment import estimate_mounting, estimate_time_offset, shift_onto
from app.core.inertial import InertialRecording, SensorTrack


@dataclass(frozen=True)
class ProposedPlace:
    """One unit's proposed body place; ``cost`` as in the module docstring (0 = perfect)."""

    device: str
    place: str
    cost: float


def _summed(recording: InertialRecording, name: str) -> InertialRecording:
    """One pseudo-sensor whose signals' magnitudes are the mean standardised magnitudes of all sensors."""
    def mean_norm(kind):
        rows = []
        for track in recording.sensors:
            mag = np.linalg.norm(getattr(track, kind), axis=1)
            rows.append((mag - np.nanmean(mag)) / (np.nanstd(mag) or 1.0))
        return np.nanmean(np.vstack(rows), axis=0)
    n = recording.n_frames
    gyr, acc = np.zeros((n, 3)), np.zeros((n, 3))
    gyr[:, 0], acc[:, 0] = mean_norm("gyr"), mean_norm("acc")
    track = SensorTrack(name, acc=acc, gyr=gyr, mag=np.full((n, 3), np.nan), quat=np.full((n, 4), np.nan))
    return replace(recording, sensors=(track,))


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return 0.0
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def pair_cost(real: SensorTrack, virtual: SensorTrack) -> float:
    """Cost of putting unit ``real`` on the place of ``virtual`` (one time base)."""
    r_gyr = _corr(np.linalg.norm(real.gyr, axis=1), np.linalg.norm(virtual.gyr, axis=1))
    r_acc = _corr(np.linalg.norm(real.acc, axis=1), np.linalg.norm(virtual.acc, axis=1))
    try:
        _, up_rms_deg = estimate_mounting(real, virtual)
    except ValueError:
        up_rms_deg = 90.0
    return (1.0 - r_gyr) + (1.0 - r_acc) + np.radians(up_rms_deg)


def duplicate_units(real: InertialRecording) -> dict[str, str]:
    """Units whose samples are identical to an earlier unit's (unit -> that unit): duplicated exports."""
    same = {}
    for i, a in enumerate(real.sensors):
        for b in real.sensors[:i]:
            if b.name not in same and np.array_equal(a.acc, b.acc, equal_nan=True) \
                    and np.array_equal(a.gyr, b.gyr, equal_nan=True):
                same[a.name] = b.name
                break
    return same


def propose_mapping(real: InertialRecording, virtual: InertialRecording, *,
                    max_lag_s: float | None = 2.0) -> list[ProposedPlace]:
    """The best one-to-one assignment of ``real``'s units to ``virtual``'s places.

    Returns
    -------
    list of ProposedPlace
        One per assigned unit, in ``real``'s sensor order.  A unit whose
        samples duplicate another's (:func:`duplicate_units`) is never
        assigned: it would only take a place from its twin.
    """
    offset = estimate_time_offset(_summed(real, "all"), _summed(virtual, "all"), signal_kind="gyr",
                                  max_lag_s=max_lag_s)
    on_virtual = shift_onto(real, virtual, offset.offset)
    same = duplicate_units(real)
    devices = [t.name for t in real.sensors if t.name not in same]
    cost = np.array([[pair_cost(on_virtual.sensor(d), virtual.sensor(p)) for p in virtual.names]
                     for d in devices])
    rows, cols = linear_sum_assignment(cost)
    chosen = {devices[r]: ProposedPlace(devices[r], virtual.names[c], float(cost[r, c])) for r, c in zip(rows, cols)}
    return [chosen[d] for d in devices if d in chosen]
