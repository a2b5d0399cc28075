"""Reader of Xsens DOT CSV exports (one sensor per file).

A DOT export starts with a preamble of ``key:,value`` lines (``sep=,``,
``DeviceTag:,Yao``, ``OutputRate:,60Hz``...), a blank line, then the columns
``PacketCounter,SampleTimeFine,Quat_W..Z,FreeAcc_X..Z,Status``.

DOT files in sensor-fusion mode hold no raw acceleration: ``FreeAcc`` is the
acceleration in the **global** frame with gravity removed, ``a_free = q[a] - g``
with ``g = (0, 0, 9.81)``.  The local acceleration the data model wants (what
the accelerometer measures, gravity included) is therefore derived as
``a = q̄[a_free + g]``; it is exact up to the value of g the DOT firmware used
(9.81 assumed).  Rate of turn and magnetic field are not in such files (NaN).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.core.rotations import rotate_inverse
from app.io.errors import MotionFileError
from app.io.xsens.mtmanager import UnknownRateError
from app.io.xsens.names import body_place
from app.io.xsens.rates import header_rate, sample_time_rate
from app.io.xsens.table import parse_table, place_on_grid, read_lines, unwrap_counter

GRAVITY = np.array([0.0, 0.0, 9.81])  # what an accelerometer at rest measures, global frame
QUAT = ("Quat_W", "Quat_X", "Quat_Y", "Quat_Z")
FREE_ACC = ("FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z")
SAMPLE_TIME_TICKS_PER_S = 1_000_000.0  # DOT SampleTimeFine counts microseconds (16667 per sample at 60 Hz)


def _preamble(path: Path, lines: list[str]) -> tuple[dict[str, str], int]:
    header: dict[str, str] = {}
    for i, line in enumerate(lines):
        if line.startswith("PacketCounter"):
            return header, i
        if ":" in line:
            key, value = line.split(":", 1)
            header[key.strip()] = value.strip().lstrip(",").strip()
    raise MotionFileError(path, "is not an Xsens DOT export: no column line starting with PacketCounter")


def read_xsens_dot(path, *, rate: float | None = None, name: str | None = None) -> InertialRecording:
    """Read one Xsens DOT CSV export.

    Parameters
    ----------
    path : str or Path
    rate : float, optional
        Hz, used only when the file has neither ``OutputRate`` nor
        SampleTimeFine values.
    name : str, optional
        Sensor name; default the body place implied by the file-name tag
        before the first ``_`` (``LTibia_2021...csv`` -> ``"left_lower_leg"``).

    Returns
    -------
    InertialRecording
        One sensor; ``acc`` derived as ``q̄[FreeAcc + (0, 0, 9.81)]`` (m/s²,
        sensor frame), ``quat`` sensor -> global, ``global_acc`` the file's
        FreeAcc (m/s², global, gravity removed), ``gyr`` and ``mag`` NaN.
        Samples missing by the packet counter are NaN rows
        (``provenance.details["dropped_samples"]``).
    """
    path = Path(path)
    lines = read_lines(path)
    if not any(line.strip() for line in lines):
        raise MotionFileError(path, "is empty")
    header, col_line = _preamble(path, lines)
    table = parse_table(path, lines, col_line, ",")
    missing = [c for c in ("PacketCounter", *QUAT, *FREE_ACC) if c not in table.index]
    if missing:
        raise MotionFileError(path, f"is missing the column(s) {', '.join(missing)}; export the DOT data in "
                                    "sensor fusion mode with quaternion and free acceleration")
    counter, keep = unwrap_counter(path, table.column("PacketCounter"), table.line_numbers)
    signals = np.hstack([table.block(QUAT), table.block(FREE_ACC)])[keep]
    found = header_rate(path, "OutputRate", header.get("OutputRate", ""))
    rate_source = "header"
    if found is None and table.has("SampleTimeFine"):
        stf = table.column("SampleTimeFine")[keep]
        ok = np.isfinite(np.diff(stf))
        if ok.any():
            per_sample = np.mod(np.diff(stf)[ok], 2.0 ** 32) / np.diff(counter)[ok]
            found, rate_source = sample_time_rate(path, per_sample, SAMPLE_TIME_TICKS_PER_S), "SampleTimeFine"
    if found is None:
        if rate is None:
            raise UnknownRateError(path, "the sampling rate is unknown: no OutputRate line and no SampleTimeFine "
                                         "values; pass it explicitly, e.g. read_xsens_dot(path, rate=60.0)")
        found, rate_source = float(rate), "argument"
    counter, signals, dropped = place_on_grid(counter, signals, path)
    quat, free = signals[:, :4], signals[:, 4:]
    acc = rotate_inverse(quat, free + GRAVITY)
    nan3 = np.full_like(acc, np.nan)
    sensor_name = name or body_place(path.stem.split("_")[0])
    track = SensorTrack(name=sensor_name, acc=acc, gyr=nan3, mag=nan3, quat=quat, counter=counter,
                        device_id=None, global_acc=free)
    details = {"header": header, "columns": list(table.columns), "dropped_samples": dropped,
               "rate_source": rate_source, "device_tag": header.get("DeviceTag"),
               "acc_derived_from": "FreeAcc + (0, 0, 9.81) rotated into the sensor frame",
               "first_counter": int(counter[0])}
    return InertialRecording(sensors=(track,), rate=found,
                             provenance=Provenance(source=str(path), format="xsens_dot", details=details))
