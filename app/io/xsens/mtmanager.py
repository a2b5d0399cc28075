"""Reader of Xsens MT Manager text exports (one sensor per file).

Two generations exist and both are read:

* legacy MTx era (MT Manager 2.x/3.x): ``// Sample rate: 50.0Hz`` header, tab
  separated with a trailing tab, ``Counter Acc_X.. Gyr_X.. Mag_X..`` and
  ``Quat_w Quat_x Quat_y Quat_z`` (or ``Latitude Longitude Altitude`` and then
  no orientation);
* current (MT Manager 4+/MTw): optional ``// Update Rate: 100.0Hz`` header,
  comma or tab separated, ``PacketCounter,SampleTimeFine,...`` with
  ``Quat_q0..q3`` or a rotation matrix ``Mat[i][j]``, empty columns allowed.

Units are the Xsens defaults: acceleration m/s² (gravity included), rate of
turn rad/s, magnetic field in a.u. (normalised to the earth field), all in the
sensor frame; the orientation rotates sensor -> global.  docs/xsens_formats.md
describes the mapping in full.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.core.rotations import from_matrices
from app.io.errors import MotionFileError
from app.io.xsens.names import device_id_from_filename, device_id_from_header
from app.io.xsens.rates import header_rate, sample_time_rate
from app.io.xsens.table import TextTable, parse_table, place_on_grid, read_lines, \
    unwrap_counter

ACC = ("Acc_X", "Acc_Y", "Acc_Z")
GYR = ("Gyr_X", "Gyr_Y", "Gyr_Z")
MAG = ("Mag_X", "Mag_Y", "Mag_Z")
QUAT_CURRENT = ("Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3")
QUAT_LEGACY = ("Quat_w", "Quat_x", "Quat_y", "Quat_z")
# Mat[i][j] is row i, column j of R_GS (sensor -> global): with it the
# accelerometer at rest reads R^T (0, 0, g), checked on the OpenSense exports.
MATRIX = tuple(f"Mat[{i}][{j}]" for i in (1, 2, 3) for j in (1, 2, 3))
SAMPLE_TIME_TICKS_PER_S = 10_000.0  # SampleTimeFine counts 10 kHz ticks on MTi/MTw
BODY_PLACE_KEY = "Body Place"  # written by app.io.xsens.writer so names round-trip
_RATE_KEYS = ("update rate", "sample rate", "output rate")
_COUNTERS = ("PacketCounter", "Counter")


class UnknownRateError(MotionFileError):
    """The file states no sampling rate and none was given (the trial reader
    catches it to use the rate of the trial's other sensors)."""


def split_header(path: Path, lines: list[str]) -> tuple[dict[str, str], int]:
    """``//`` header lines as a dict and the index of the column line."""
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and (lines[i].startswith("//") or not lines[i].strip()):
        text = lines[i][2:].strip()
        if ":" in text:
            key, value = text.split(":", 1)
            header[key.strip()] = value.strip()
        i += 1
    if i == len(lines):
        raise MotionFileError(path, "is empty" if not header else "has a header but no column line or samples")
    return header, i


def _separator(line: str) -> str:
    return "\t" if "\t" in line else ("," if "," in line else ";" if ";" in line else "\t")


def _rate(path: Path, header: dict[str, str], table: TextTable, counter: np.ndarray | None,
          keep: np.ndarray | None, rate: float | None) -> tuple[float, str]:
    for key, value in header.items():
        if key.lower() in _RATE_KEYS and (found := header_rate(path, f"'// {key}'", value)):
            return found, "header"
    if counter is not None and table.has("SampleTimeFine"):
        stf = table.column("SampleTimeFine")[keep]
        ok = np.isfinite(stf[1:]) & np.isfinite(stf[:-1])
        if ok.sum() >= 1:
            ticks = np.mod(np.diff(stf)[ok], 2.0 ** 32)  # SampleTimeFine is 32-bit
            per_sample = ticks / np.diff(counter)[ok]
            return sample_time_rate(path, per_sample, SAMPLE_TIME_TICKS_PER_S), "SampleTimeFine"
    if rate is not None:
        return float(rate), "argument"
    raise UnknownRateError(path, "the sampling rate is unknown: the file has no '// Update Rate' header and no "
                                "SampleTimeFine values; pass it explicitly, e.g. read_mtmanager(path, rate=100.0)")


def _orientation(table: TextTable, path=None) -> tuple[np.ndarray, str]:
    n = len(table.values)
    for names in (QUAT_CURRENT, QUAT_LEGACY):
        if table.has(*names):
            quat = table.block(names)
            quat[np.all(quat == 0, axis=1)] = np.nan  # an all-zero quaternion means "no orientation"
            return quat, "quaternion"
    if table.has(*MATRIX):
        matrices = table.block(MATRIX).reshape(n, 3, 3)
        ok = np.isfinite(matrices).all(axis=(1, 2))
        det = np.ones(n)
        det[ok] = np.linalg.det(matrices[ok])
        bad = np.flatnonzero(ok & ~((det > 0.5) & (det < 1.5)))  # a rotation has determinant 1
        if bad.size:
            raise MotionFileError(path or "the export", f"line {int(table.line_numbers[bad[0]])}: the rotation "
                                  f"matrix Mat[i][j] is not a rotation (determinant {det[bad[0]]:.3g})")
        return from_matrices(matrices), "rotation matrix"
    return np.full((n, 4), np.nan), "none"


def _vectors(table: TextTable, names) -> np.ndarray:
    return table.block(names) if table.has(*names) else np.full((len(table.values), 3), np.nan)


def read_mtmanager(path, *, rate: float | None = None, name: str | None = None) -> InertialRecording:
    """Read one MT Manager text export.

    Parameters
    ----------
    path : str or Path
    rate : float, optional
        Sampling rate in Hz, used only when the file states none (no header
        and no SampleTimeFine).
    name : str, optional
        Sensor name; default the ``// Body Place`` header, else the device id
        (header or ``_XXXXXXXX`` file-name suffix), else the file stem.

    Returns
    -------
    InertialRecording
        One :class:`SensorTrack` of T samples on a uniform grid: samples
        missing by the (unwrapped, 16-bit) counter are NaN rows and their
        number is ``provenance.details["dropped_samples"]``.  ``counter`` holds
        the unwrapped counter (int64, starting at the file's first value).

    Raises
    ------
    MotionFileError
        Empty file, not an MT Manager export, missing Acc columns, a value
        that is not a number (the line is named), unknown rate.
    """
    path = Path(path)
    lines = read_lines(path)
    if not any(line.strip() for line in lines):
        raise MotionFileError(path, "is empty")
    header, col_line = split_header(path, lines)
    sep = _separator(lines[col_line])
    first = [c.strip() for c in lines[col_line].split(sep)]
    counter_col = next((c for c in _COUNTERS if c in first), None)
    if counter_col is None and not any(c.startswith(("Acc_", "Quat_", "Mat[")) for c in first):
        raise MotionFileError(path, f"is not an Xsens MT Manager export: line {col_line + 1} should name "
                                    f"columns such as PacketCounter, Acc_X ... but reads {lines[col_line][:80]!r}")
    table = parse_table(path, lines, col_line, sep)
    missing = [c for c in ACC if c not in table.index]
    if missing:
        raise MotionFileError(path, f"is missing the column(s) {', '.join(missing)}; export the calibrated "
                                    "acceleration from MT Manager")
    counter = keep = None
    values = table.values
    dropped = 0
    if counter_col is not None:
        counter, keep = unwrap_counter(path, table.column(counter_col), table.line_numbers)
        values = values[keep]
    found_rate, rate_source = _rate(path, header, table, counter, keep, rate)
    quat, orientation_source = _orientation(table, path)
    signals = np.hstack([_vectors(table, ACC), _vectors(table, GYR), _vectors(table, MAG), quat])
    if keep is not None:
        signals = signals[keep]
        counter, signals, dropped = place_on_grid(counter, signals, path)
    device_id = device_id_from_header(header) or device_id_from_filename(path)
    sensor_name = name or header.get(BODY_PLACE_KEY) or device_id or path.stem
    track = SensorTrack(name=sensor_name, acc=signals[:, 0:3], gyr=signals[:, 3:6], mag=signals[:, 6:9],
                        quat=signals[:, 9:13], counter=counter, device_id=device_id)
    details = {
        "generation": "current" if counter_col == "PacketCounter" or counter_col is None else "legacy MTx",
        "header": dict(header),
        "columns": list(table.columns),
        "device_id": device_id,
        "dropped_samples": dropped,
        "repeated_samples": int(len(keep) - keep.sum()) if keep is not None else 0,
        "rate_source": rate_source,
        "orientation": orientation_source,
        "first_counter": int(counter[0]) if counter is not None else None,
        "truncated_last_line": table.truncated_last_line,
        "firmware": header.get("Firmware Version"),
    }
    return InertialRecording(sensors=(track,), rate=found_rate,
                             provenance=Provenance(source=str(path), format="mtmanager", details=details))
