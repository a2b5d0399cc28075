"""Combine the per-sensor Xsens files of one trial into one recording.

MT Manager (and the DOT app) write one file per unit.  Units of one trial share
the sample counter of the wireless master, so aligning them on the unwrapped
counter gives sample-exact synchrony; the result covers the span every sensor
recorded (the common span), and sensors are named by body place through a
device mapping such as ``resources/devices/neura_sparse.toml``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording
from app.core.motion import Provenance
from app.io.errors import MotionFileError, read_toml
from app.io.toml_schema import check_mapping_file
from app.io.xsens.detect import detect_xsens_format
from app.io.xsens.dot import read_xsens_dot
from app.io.xsens.mtmanager import UnknownRateError, read_mtmanager
from app.io.xsens.table import COUNTER_MODULUS
from app.paths import resources_dir

_READERS = {"mtmanager": read_mtmanager, "xsens_dot": read_xsens_dot}


def load_device_mapping(path) -> dict[str, str]:
    """Device id -> body place from a device file.

    Parameters
    ----------
    path : str or Path
        A TOML file with ``[[sensors]]`` tables holding ``device_id`` and
        ``name``, or the bare name of one in ``resources/devices``
        (``"neura_sparse"``).

    Returns
    -------
    dict
        Upper-case device id -> body place, in file order.
    """
    path = Path(path)
    if not path.exists() and path.suffix == "" and (resources_dir() / "devices" / f"{path}.toml").exists():
        path = resources_dir() / "devices" / f"{path}.toml"
    data = read_toml(path, "the device mapping")
    check_mapping_file(path, data)
    mapping: dict[str, str] = {}
    for k, entry in enumerate(data.get("sensors", []), start=1):
        if not isinstance(entry, dict) or "device_id" not in entry or "name" not in entry:
            raise MotionFileError(path, f"sensor entry {k} needs both device_id and name")
        mapping[str(entry["device_id"]).upper()] = str(entry["name"])
    if not mapping:
        raise MotionFileError(path, "device mapping lists no [[sensors]] with device_id and name")
    return mapping


def _what_else(folder: Path) -> str:
    """A hint when a folder opened as a trial holds motion files of another kind."""
    counts: dict[str, int] = {}
    for path in folder.iterdir():
        suffix = path.suffix.lower()
        if suffix in (".c3d", ".amc", ".asf"):
            counts[suffix] = counts.get(suffix, 0) + 1
    if not counts:
        return ""
    found = ", ".join(f"{n} {suffix[1:].upper()}" for suffix, n in sorted(counts.items()))
    return f" (it holds {found} files: open one of them, or index the folder with `xmodal index`)"


def _trial_files(source) -> tuple[list[Path], Path]:
    if isinstance(source, (str, Path)) and Path(source).is_dir():
        folder = Path(source)
        files = sorted(p for p in folder.iterdir() if p.is_file() and detect_xsens_format(p) in _READERS)
        if not files:
            raise MotionFileError(folder, "holds no MT Manager or Xsens DOT exports" + _what_else(folder))
        return files, folder
    files = [Path(source)] if isinstance(source, (str, Path)) else [Path(p) for p in source]
    if not files:
        raise MotionFileError("(no files)", "no sensor files were given for the trial")
    return files, files[0].parent


def _read_one(path: Path, rate: float | None) -> InertialRecording:
    fmt = detect_xsens_format(path)
    if fmt not in _READERS:
        if not path.exists():
            raise MotionFileError(path, "does not exist")
        raise MotionFileError(path, "is not an MT Manager or Xsens DOT export")
    return _READERS[fmt](path, rate=rate)


def _read_all(files: list[Path], rate: float | None) -> list[InertialRecording]:
    """Read every file; files without a stated rate (e.g. headerless MT Manager
    exports) take the rate of the trial's other files."""
    recordings: dict[Path, InertialRecording] = {}
    unknown = []
    for path in files:
        try:
            recordings[path] = _read_one(path, rate)
        except UnknownRateError:
            unknown.append(path)
    if unknown:
        if not recordings:
            raise UnknownRateError(unknown[0], "no file of the trial states its sampling rate; pass it, e.g. "
                                               "read_xsens_trial(folder, rate=100.0)")
        shared = next(iter(recordings.values())).rate
        for path in unknown:
            recordings[path] = _read_one(path, shared)
    return [recordings[p] for p in files]


def read_xsens_trial(paths_or_folder, mapping: dict[str, str] | None = None, *,
                     rate: float | None = None) -> InertialRecording:
    """One recording from the per-sensor files of a trial.

    Parameters
    ----------
    paths_or_folder : folder, path, or iterable of paths
        A folder is searched for MT Manager / DOT exports (other files such as
        calibration tables are skipped).
    mapping : dict, optional
        Device id -> body place (see :func:`load_device_mapping`); sensors
        without an entry keep their own name (body-place header or device id).
    rate : float, optional
        Hz, for trials whose files state no rate at all.

    Returns
    -------
    InertialRecording
        All sensors over the common counter span, in file order.
        ``provenance.details``: ``files``, ``counter_span`` (first, last
        unwrapped counter), ``trimmed`` (samples cut per sensor at start and
        end), ``dropped_samples`` per sensor (within the span).

    Raises
    ------
    MotionFileError
        A file cannot be read, rates differ, sensors do not overlap in time,
        or two sensors end up with the same name.
    """
    files, origin = _trial_files(paths_or_folder)
    recordings = _read_all(files, rate)
    rates = {r.rate for r in recordings}
    if max(rates) - min(rates) > 1e-6 * max(rates):
        listing = ", ".join(f"{Path(r.provenance.source).name}: {r.rate:g} Hz" for r in recordings)
        raise MotionFileError(origin, f"the sensors of one trial must share a rate, but they differ ({listing})")
    tracks = [r.sensors[0] for r in recordings]
    spans = []
    for track in tracks:
        counter = track.counter if track.counter is not None else np.arange(track.n_frames)
        first = int(counter[0])
        if spans:
            # files unwrap independently from their first value; bring each to
            # the 65536-cycle nearest the first file's start
            first -= COUNTER_MODULUS * round((first - spans[0][0]) / COUNTER_MODULUS)
        spans.append((first, first + track.n_frames - 1))
    start, stop = max(s[0] for s in spans), min(s[1] for s in spans)
    if start > stop:
        listing = "; ".join(f"{t.name}: {a}..{b}" for t, (a, b) in zip(tracks, spans))
        raise MotionFileError(origin, f"the sensors do not overlap in time (sample counters {listing})")
    aligned, trimmed, dropped = [], {}, {}
    for track, (first, last), recording in zip(tracks, spans, recordings):
        name = (mapping or {}).get((track.device_id or "").upper(), track.name)
        part = track.take(slice(start - first, stop - first + 1))
        counter = np.arange(start, stop + 1, dtype=np.int64)
        aligned.append(replace(part, name=name, counter=counter))
        trimmed[name] = (start - first, last - stop)
        missing = ~np.isfinite(part.acc).any(axis=1)
        dropped[name] = int(missing.sum())
    names = [t.name for t in aligned]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise MotionFileError(origin, f"several files give the sensor name(s) {duplicates}; check the device "
                                      "mapping or pass only one file per sensor")
    first_rec = recordings[0].provenance
    details = {"files": [str(p) for p in files], "counter_span": (start, stop), "trimmed": trimmed,
               "dropped_samples": dropped, "device_ids": {t.name: t.device_id for t in aligned},
               "mapping_used": mapping is not None}
    return InertialRecording(sensors=tuple(aligned), rate=recordings[0].rate,
                             provenance=Provenance(source=str(origin), format=first_rec.format, details=details))
