"""The plotted signals of a sensor, and the measured-over-virtual overlay.

Everything is derived with the core's feature functions
(:func:`app.core.features.pipeline.sample_features`), converted to degrees for display.
Pure numpy, no Qt: built in the loader thread or, for a new time offset, on the
GUI thread in a few milliseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.alignment import estimate_time_offset, shift_onto
from app.core.features.pipeline import sample_features
from app.core.inertial import InertialRecording, SensorTrack
from app.core.resample import valid_runs


@dataclass(frozen=True)
class SensorSignals:
    """What the plots draw for one sensor.

    Parameters
    ----------
    theta_tilde, phi_tilde : (T,) float, degrees
        Pitch and roll from the normalised acceleration (v_â, eqs. 2-5).
    theta, phi : (T,) float, degrees
        Pitch and roll from the gravity direction (v_ĝ, eqs. 6-9); NaN without orientations.
    acc : (T, 3) float, m/s²
        Local acceleration, sensor frame.
    """

    theta_tilde: np.ndarray
    phi_tilde: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    acc: np.ndarray

    def gap_runs(self) -> list[tuple[int, int]]:
        """(start, stop) frame runs where the sensor has no acceleration (a gap)."""
        return valid_runs(~np.isfinite(self.acc).all(axis=1))


def track_signals(track: SensorTrack) -> SensorSignals:
    """The :class:`SensorSignals` of one track."""
    tilde = np.degrees(sample_features("ahat", track.acc[:, None]))  # one sensor: (T, 2)
    if track.has_orientation:
        grav = np.degrees(sample_features("ghat", track.acc[:, None], track.quat[:, None]))
    else:
        grav = np.full_like(tilde, np.nan)
    return SensorSignals(theta_tilde=tilde[:, 0], phi_tilde=tilde[:, 1], theta=grav[:, 0], phi=grav[:, 1],
                         acc=np.array(track.acc))


def signals_of(recording: InertialRecording) -> dict[str, SensorSignals]:
    """Signals of every sensor, by sensor name."""
    return {track.name: track_signals(track) for track in recording.sensors}


@dataclass(frozen=True)
class MeasuredOverlay:
    """A real recording shifted onto the virtual sensors' time base.

    Parameters
    ----------
    recording : InertialRecording
        The real recording as read (its own rate and clock).
    offset_s : float
        Real time ``t`` belongs to virtual time ``t + offset_s``
        (the convention of :mod:`app.core.alignment`).
    signals : dict of str to SensorSignals
        Per shared sensor name, on the virtual time base (NaN outside the real recording).
    """

    recording: InertialRecording
    offset_s: float
    signals: dict[str, SensorSignals]


def shared_names(real: InertialRecording, virtual: InertialRecording) -> list[str]:
    """Sensor names both recordings have, in the virtual recording's order."""
    return [name for name in virtual.names if name in real.names]


def overlay_at(real: InertialRecording, virtual: InertialRecording, offset_s: float) -> MeasuredOverlay:
    """The overlay of ``real`` over ``virtual`` at a given time offset."""
    names = shared_names(real, virtual)
    if not names:
        raise ValueError(f"{real.provenance.source} has sensors {list(real.names)}, none of which is among "
                         f"the virtual sensors {list(virtual.names)}")
    shifted = shift_onto(real.select(names), virtual, offset_s)
    return MeasuredOverlay(recording=real, offset_s=float(offset_s), signals=signals_of(shifted))


def estimate_offset(real: InertialRecording, virtual: InertialRecording) -> float:
    """Automatic time offset in seconds, by cross-correlating acceleration magnitudes."""
    return estimate_time_offset(real, virtual, signal_kind="acc", sensors=shared_names(real, virtual)).offset


def prepare_overlay(real: InertialRecording, virtual: InertialRecording,
                    offset_s: float | None = None) -> MeasuredOverlay:
    """The overlay of ``real`` over ``virtual``, its offset estimated when ``offset_s`` is None.

    The expensive part of opening a recording beside a mocap file (resampling, cross-correlation,
    features of every shared sensor), so the window runs it in a worker.

    Raises
    ------
    ValueError
        If the recordings share no sensor.
    """
    if offset_s is None:
        if not shared_names(real, virtual):
            overlay_at(real, virtual, 0.0)  # raises the "no shared sensor" message
        offset_s = estimate_offset(real, virtual)
    return overlay_at(real, virtual, offset_s)
