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
:func:`app.io.xsens.mtmanager.read_mtmanager` reads the gaps back as NaN at
the same frames.  Values carry 9 significant digits.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording
from app.io.atomic import commit, temporary_path
from app.io.errors import MotionFileError
from app.io.safe_names import MAX_STEM, clean_text, inside, safe_token
from app.io.xsens.mtmanager import ACC, BODY_PLACE_KEY, GYR, MAG, QUAT_CURRENT
from app.io.xsens.table import COUNTER_MODULUS

COLUMNS = ("PacketCounter", *ACC, *GYR, *MAG, *QUAT_CURRENT)
_SIGNIFICANT = "%.9g"


def file_name(stem: str, track) -> str:
    """``<stem>-<place>_<DEVICEID>.txt``, ``<stem>-<place>.txt`` without a device id, and
    ``<stem>_<DEVICEID>.txt`` (MT Manager's own pattern) for a unit named by its device id alone (a
    recording whose places are not known yet: ``take-00300A10_00300A10.txt`` repeated it, issue 24).

    The one naming function of every export (the recorder of ``xmodal record`` and of the window's
    capture, ``export-sensors``, the demo data); the header, not the name, is what the reader trusts.
    ``track`` is anything with ``name`` and ``device_id`` (a :class:`SensorTrack`).
    """
    # every piece sanitised and bounded (a label "p/../../x" or "hip\nx" must not become a path or a line)
    head = safe_token(stem, fallback="export", limit=MAX_STEM)
    device = safe_token(track.device_id, fallback="device") if track.device_id else ""
    if device and str(track.name).strip().upper() == str(track.device_id).strip().upper():
        return f"{head}_{device}.txt"
    return f"{head}-{safe_token(track.name)}" + (f"_{device}" if device else "") + ".txt"


def _header(rate: float, track) -> list[str]:
    lines = ["// Start Time: Unknown", f"// Update Rate: {float(rate)!r}Hz"]
    if track.device_id:
        lines.append(f"// Device ID: {clean_text(track.device_id)}")
    lines.append(f"// {BODY_PLACE_KEY}: {clean_text(track.name)}")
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


@dataclass(frozen=True)
class ExportSensor:
    """Name (body place) and device id (8 hex digits or None) of one export."""

    name: str
    device_id: str | None = None


class MtManagerStream:
    """One MT Manager export per sensor, written as the samples arrive.

    The headers are written on opening; :meth:`write` appends rows.  The live
    recorder streams a take through this (memory stays flat however long the
    take, the exports are on disk as it records); :func:`write_mtmanager`
    writes a whole recording through it.  Use as a context manager, or call
    :meth:`close` (or :meth:`discard` to remove the files again).

    Parameters
    ----------
    folder : str or Path
        Created if missing.
    stem : str
        Start of every file name (see :func:`file_name`).
    sensors : sequence of ExportSensor (or SensorTrack)
        One file each, in this order.
    rate : float
        Sampling rate, Hz (the header's Update Rate).
    atomic : bool
        Write each file under a unique temporary name and rename it into place on :meth:`close`
        (fsync'd, folder fsync'd), so an existing export of the same name is replaced only by a
        complete one and :meth:`discard` never removes it (:func:`write_mtmanager`).  The live
        recorder streams without it, so its exports are on disk while it records.
    """

    def __init__(self, folder, *, stem: str, sensors, rate: float, atomic: bool = False):
        self.folder = Path(folder)
        self.atomic = atomic
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise MotionFileError(self.folder, f"cannot create the output folder ({exc.strerror or exc})") from None
        names = [file_name(stem, sensor) for sensor in sensors]
        if len(set(names)) != len(names):
            raise MotionFileError(self.folder, f"sensor names {[s.name for s in sensors]} give clashing file names")
        self.paths = tuple(inside(self.folder, name) for name in names)
        self._files = []
        self._writing = self.paths
        try:
            if atomic:
                self._writing = tuple(temporary_path(path) for path in self.paths)
            for path, sensor in zip(self._writing, sensors):
                handle = self._open(path)
                self._files.append(handle)
                self._put(path, handle, "\n".join(_header(rate, sensor) + ["\t".join(COLUMNS)]) + "\n")
        except MotionFileError:
            self.discard()  # no half-made set of exports left behind
            raise

    def _open(self, path: Path):
        # O_EXCL | O_NOFOLLOW: a stream creates its files (the recorder's take folder is its own, the
        # atomic temporaries are new); it never truncates another writer's file or writes through a link
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
        try:
            if self.atomic:
                flags &= ~os.O_EXCL  # the unique, empty temporary file made for this stream
            return open(os.open(path, flags, 0o666), "w", encoding="utf-8")
        except FileExistsError:
            raise MotionFileError(path, "exists already; it is not overwritten (another recording?)") from None
        except OSError as exc:
            raise MotionFileError(path, f"cannot be written ({exc.strerror or exc})") from None

    @staticmethod
    def _put(path: Path, handle, text: str) -> None:
        try:
            handle.write(text)
        except OSError as exc:
            raise MotionFileError(path, f"cannot be written ({exc.strerror or exc})") from None

    def write(self, k: int, counter: np.ndarray, values: np.ndarray) -> None:
        """Append frames to sensor ``k``: ``counter`` (T,) packet counters (taken mod 2^16), ``values``
        (T, 13) acc m/s², gyr rad/s, mag a.u., quaternion (w, x, y, z); NaN = missing."""
        if len(counter):
            self._put(self.paths[k], self._files[k], "\n".join(_format_rows(counter, values)) + "\n")

    def flush(self) -> None:
        """Hand what was written to the operating system (the raw log, not these, is fsync'd)."""
        for path, handle in zip(self.paths, self._files):
            try:
                handle.flush()
            except OSError as exc:
                raise MotionFileError(path, f"cannot be written ({exc.strerror or exc})") from None

    def close(self) -> None:
        """Close every file; MotionFileError names the first whose last rows could not be written."""
        failed = None
        for path, handle in zip(self.paths, self._files):
            try:
                handle.close()
            except OSError as exc:
                failed = failed or MotionFileError(path, f"cannot be written ({exc.strerror or exc})")
        if failed is None and self.atomic:
            try:
                for temporary, path in zip(self._writing, self.paths):
                    commit(temporary, path)
            except OSError as exc:
                failed = MotionFileError(self.folder, f"the exports cannot be renamed into place "
                                                      f"({exc.strerror or exc})")
        if failed is not None:
            if self.atomic:
                self._remove(self._writing)
            raise failed

    @staticmethod
    def _remove(paths) -> None:
        for path in paths:
            try:
                path.unlink(missing_ok=True)
            except OSError:
                pass

    def discard(self) -> None:
        """Close and remove the files (nothing was recorded, or they broke off)."""
        for handle in self._files:
            try:
                handle.close()
            except OSError:
                pass  # the file goes anyway
        self._remove(self._writing)  # with atomic, only the temporary files: an older export stays

    def __enter__(self) -> "MtManagerStream":
        return self

    def __exit__(self, exc_type, *_exc) -> None:
        if exc_type is not None and self.atomic:
            self.discard()  # a failed whole-recording write leaves the older exports as they were
        else:
            self.close()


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
        The files, in sensor order; :func:`app.io.xsens.trial.read_xsens_trial`
        on them gives the same sensors, names and numbers (to 9 digits).
    """
    with MtManagerStream(folder, stem=stem, sensors=recording.sensors, rate=recording.rate, atomic=True) as out:
        for k, track in enumerate(recording.sensors):
            # Counters of a trial are shared, so keep them; without one, number the frames.
            counter = track.counter if track.counter is not None else np.arange(track.n_frames)
            out.write(k, counter, np.hstack([track.acc, track.gyr, track.mag, track.quat]))
    return list(out.paths)
