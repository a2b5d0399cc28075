"""Reader of the per-sensor data in Xsens MVN XML exports (``.mvnx``).

An MVNX file holds a whole MVN body model; this reader takes only the
inertial sensors (``<sensors><sensor label="Pelvis"/>...``) and, per frame of
type ``normal``, the space-separated per-sensor arrays:

* ``sensorOrientation`` -- 4 values per sensor, ``(q0, q1, q2, q3)`` =
  ``(w, x, y, z)``, sensor -> MVN global frame (Z up);
* ``sensorFreeAcceleration`` -- 3 per sensor, global frame, gravity removed
  (MVN 2018+): local acc is derived as ``q̄[free + (0, 0, 9.81)]``;
* ``sensorAcceleration`` -- 3 per sensor, sensor frame, gravity included
  (older MVN versions), used directly when present;
* ``sensorMagneticField`` -- 3 per sensor, sensor frame, a.u.;
* ``sensorAngularVelocity`` -- 3 per sensor, sensor frame, rad/s, if present.

Sensors are named by body place (``"LeftLowerLeg"`` -> ``"left_lower_leg"``,
``"Pelvis"`` -> ``"hip"``) with the MVN label kept as ``device_id``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.core.rotations import rotate_inverse
from app.io.errors import MotionFileError, check_regular_file, short_quote
from app.io.safe_names import check_sensor_names
from app.io.xsens.names import body_place
from app.io.xsens.table import place_on_grid

GRAVITY = np.array([0.0, 0.0, 9.81])
_FIELDS = {"sensorOrientation": 4, "sensorFreeAcceleration": 3, "sensorAcceleration": 3,
           "sensorMagneticField": 3, "sensorAngularVelocity": 3}


def _local(tag: str) -> str:
    """Tag without the XML namespace (``{http://www.xsens.com/mvn/mvnx}frame`` -> ``frame``)."""
    return tag.rsplit("}", 1)[-1]


def _children(element, name: str):
    return [child for child in element if _local(child.tag) == name]


def _parse(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except OSError as exc:
        raise MotionFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    except ET.ParseError as exc:
        raise MotionFileError(path, f"is not valid XML ({exc})") from None
    except (LookupError, ValueError, UnicodeError) as exc:  # e.g. encoding="UTF-1" in the XML declaration
        raise MotionFileError(path, f"cannot be decoded ({exc})") from None


def _index(path: Path, frame, default: int) -> int:
    """A frame's ``index`` attribute as a whole number from 0 to 2**31 - 1."""
    text = frame.get("index")
    if text is None:
        return default
    if not text.strip().isascii() or not text.strip().isdigit() or len(text.strip()) > 10 or int(text) >= 2**31:
        raise MotionFileError(path, f"frame index {short_quote(text)} is not a whole number from 0 to {2**31 - 1}")
    return int(text)


def _number(path: Path, element, name: str, *, positive: bool = False) -> float:
    text = element.get(name)
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise MotionFileError(path, f"{name}={short_quote(text)} is not a number") from None
    if not np.isfinite(value) or (positive and value <= 0):
        raise MotionFileError(path, f"{name}={short_quote(text)} is not a {'positive ' if positive else ''}"
                                    "finite number")
    return value


def _frames(path: Path, subject, n_sensors: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    frames_el = next(iter(_children(subject, "frames")), None)
    if frames_el is None:
        raise MotionFileError(path, "has no <frames> element")
    indices, data = [], {name: [] for name in _FIELDS}
    for frame in _children(frames_el, "frame"):
        if frame.get("type") != "normal":
            continue  # calibration poses (npose, tpose, identity) are not samples
        values = {_local(child.tag): child.text for child in frame}
        for name, width in _FIELDS.items():
            text = values.get(name)
            if text is None:
                data[name].append(None)
                continue
            try:
                row = np.array(text.split(), dtype=float)
            except ValueError:
                raise MotionFileError(path, f"frame {short_quote(frame.get('index'))}: {name} holds a value that "
                                            "is not a number") from None
            if not np.isfinite(row).all():
                raise MotionFileError(path, f"frame {short_quote(frame.get('index'))}: {name} holds a value that "
                                            "is not finite")
            if row.size != width * n_sensors:
                raise MotionFileError(path, f"frame {short_quote(frame.get('index'))}: {name} has {row.size} values, "
                                            f"expected {width} for each of {n_sensors} sensors")
            data[name].append(row.reshape(n_sensors, width))
        indices.append(_index(path, frame, len(indices)))
    if not indices:
        raise MotionFileError(path, "has no frames of type 'normal' (no recorded samples)")
    stacked = {}
    for name, rows in data.items():
        if all(r is not None for r in rows):
            stacked[name] = np.stack(rows)  # (T, S, width)
        elif any(r is not None for r in rows):
            raise MotionFileError(path, f"{name} is missing in some frames")
    return np.array(indices, dtype=np.int64), stacked


def read_mvnx(path) -> InertialRecording:
    """Read the inertial sensors of an MVNX file.

    Returns
    -------
    InertialRecording
        One track per ``<sensor>``, at the subject's ``frameRate``;
        ``counter`` is the MVN frame index, frames missing by index are NaN
        rows.  ``acc`` m/s² sensor frame (derived from the free acceleration
        when the file has no sensorAcceleration), ``gyr`` rad/s (NaN if the
        file has no sensorAngularVelocity), ``mag`` a.u., ``quat`` sensor ->
        global.
    """
    path = Path(path)
    if check_regular_file(path, "an MVNX file") == 0:
        raise MotionFileError(path, "is empty")
    root = _parse(path)
    if _local(root.tag) != "mvnx":
        raise MotionFileError(path, f"is not an MVNX file (root element <{_local(root.tag)}>)")
    subject = next(iter(_children(root, "subject")), None)
    if subject is None or subject.get("frameRate") is None:
        raise MotionFileError(path, "has no <subject frameRate=...>; the sampling rate is unknown")
    rate = _number(path, subject, "frameRate", positive=True)
    sensors_el = next(iter(_children(subject, "sensors")), None)
    labels = [s.get("label") for s in _children(sensors_el, "sensor")] if sensors_el is not None else []
    if not labels:
        raise MotionFileError(path, "lists no inertial sensors (<sensors> is empty or missing)")
    check_sensor_names(path, labels, "sensor label")  # they become names in exports and file names
    indices, data = _frames(path, subject, len(labels))
    if "sensorOrientation" not in data:
        raise MotionFileError(path, "has no sensorOrientation data")
    if "sensorAcceleration" not in data and "sensorFreeAcceleration" not in data:
        raise MotionFileError(path, "has neither sensorAcceleration nor sensorFreeAcceleration")
    order = np.argsort(indices, kind="stable")
    counter, keep = indices[order], np.concatenate([[True], np.diff(indices[order]) != 0])
    tracks = []
    nan3 = np.full((len(indices), 3), np.nan)
    for k, label in enumerate(labels):
        quat = data["sensorOrientation"][:, k]
        if "sensorAcceleration" in data:
            acc, free = data["sensorAcceleration"][:, k], None
        else:
            free = data["sensorFreeAcceleration"][:, k]
            acc = rotate_inverse(quat, free + GRAVITY)
        gyr = data["sensorAngularVelocity"][:, k] if "sensorAngularVelocity" in data else nan3
        mag = data["sensorMagneticField"][:, k] if "sensorMagneticField" in data else nan3
        block = np.hstack([acc, gyr, mag, quat, nan3 if free is None else free])[order][keep]
        grid, block, dropped = place_on_grid(counter[keep], block, path)
        tracks.append(SensorTrack(name=body_place(label), acc=block[:, 0:3], gyr=block[:, 3:6],
                                  mag=block[:, 6:9], quat=block[:, 9:13], counter=grid, device_id=label,
                                  global_acc=None if free is None else block[:, 13:16]))
    mvn = next(iter(_children(root, "mvn")), None)
    details = {"mvn_version": mvn.get("version") if mvn is not None else None,
               "mvnx_version": root.get("version"), "labels": labels, "dropped_samples": dropped,
               "configuration": subject.get("configuration"), "recording_date": subject.get("recDate"),
               "acc_source": "sensorAcceleration" if "sensorAcceleration" in data
               else "sensorFreeAcceleration + (0, 0, 9.81) rotated into the sensor frame"}
    return InertialRecording(sensors=tuple(tracks), rate=rate,
                             provenance=Provenance(source=str(path), format="mvnx",
                                                   subject=subject.get("label"), details=details))
