"""Writer of MT Manager text exports (current generation), one file per sensor.

Used for the demo data, the live recorder and ``xmodal export-sensors``.  Each
file looks like what MT Manager 4 writes, so Xsens tools and other readers
(OpenSense, gaittoolbox...) take it, plus two header lines of our own that
other tools ignore::

    // Start Time: Unknown
    // Update Rate: 100.0Hz
    // Device ID: 00B40B91          (only when the sensor has a device id)
    // Body Place: hip              (the sensor name, so it round-trips)
    // Written by: xmodal
    PacketCounter<TAB>Acc_X<TAB>...<TAB>Mag_Z<TAB>Quat_q0<TAB>...<TAB>Quat_q3

Every frame is written, gaps included, as a row whose missing values read
``NaN``; the packet counter runs on without holes (16-bit, wrapping), so
:func:`app.io.xsens_mtmanager.read_mtmanager` reads the gaps back as NaN at
the same frames.  Values carry 9 significant digits.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.io.errors import MotionFileError
from app.io.xsens_mtmanager import ACC, BODY_PLACE_KEY, GYR, MAG, QUAT_CURRENT
from app.io.xsens_table import COUNTER_MODULUS

COLUMNS = ("PacketCounter", *ACC, *GYR, *MAG, *QUAT_CURRENT)
_SIGNIFICANT = "%.9g"


def _safe(text: str) -> str:
    """A file-name-safe version of a sensor name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "sensor"


def file_name(stem: str, track: SensorTrack) -> str:
    """``<stem>-<place>_<DEVICEID>.txt`` or ``<stem>-<place>.txt`` without a
    device id; the header, not the name, is what the reader trusts."""
    suffix = f"_{track.device_id}" if track.device_id else ""
    return f"{stem}-{_safe(track.name)}{suffix}.txt"


def _header(recording: InertialRecording, track: SensorTrack) -> list[str]:
    lines = ["// Start Time: Unknown", f"// Update Rate: {float(recording.rate)!r}Hz"]
    if track.device_id:
        lines.append(f"// Device ID: {track.device_id}")
    lines.append(f"// {BODY_PLACE_KEY}: {track.name}")
    lines.append("// Written by: xmodal")
    return lines


def _format_rows(counter: np.ndarray, values: np.ndarray) -> list[str]:
    """One tab-separated line per frame: the counter, then ``values`` (T, k); non-finite as ``NaN``."""
    # One %-format per row is ~3.5x faster than numpy's per-element np.char.mod (an hour of
    # 100 Hz: ~3 s per sensor instead of ~11 s); rows with a gap are rare and formatted by value.
    template = "\t".join(["%d"] + [_SIGNIFICANT] * values.shape[1])
    counts = np.mod(counter, COUNTER_MODULUS).tolist()
    rows = values.tolist()
    lines = [template % (c, *row) for c, row in zip(counts, rows)]
    for i in np.flatnonzero(~np.isfinite(values).all(axis=1)).tolist():
        lines[i] = "\t".join([str(counts[i])] + [_SIGNIFICANT % v if np.isfinite(v) else "NaN" for v in rows[i]])
    return lines


def write_mtmanager(recording: InertialRecording, folder, *, stem: str) -> list[Path]:
    """Write one MT Manager text export per sensor of ``recording``.

    Parameters
    ----------
    recording : InertialRecording
        Acc m/s², gyr rad/s, mag a.u., quat sensor -> global; NaN = gap.
    folder : str or Path
        Created if missing.
    stem : str
        Start of every file name (see :func:`file_name`).

    Returns
    -------
    list of Path
        The files, in sensor order; :func:`app.io.xsens_trial.read_xsens_trial`
        on them gives the same sensors, names and numbers (to 9 digits).
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MotionFileError(folder, f"cannot create the output folder ({exc.strerror or exc})") from None
    names = [file_name(stem, track) for track in recording.sensors]
    if len(set(names)) != len(names):
        raise MotionFileError(folder, f"sensor names {list(recording.names)} give clashing file names")
    written = []
    for track, name in zip(recording.sensors, names):
        # Counters of a trial are shared, so keep them; without one, number the frames.
        counter = track.counter if track.counter is not None else np.arange(track.n_frames)
        values = np.hstack([track.acc, track.gyr, track.mag, track.quat])
        lines = _header(recording, track) + ["\t".join(COLUMNS)] + _format_rows(counter, values)
        path = folder / name
        try:
            path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        except OSError as exc:
            raise MotionFileError(path, f"cannot be written ({exc.strerror or exc})") from None
        written.append(path)
    return written
