"""Types and ranges of the placement and device-mapping TOML files, checked before they are used.

The readers (:mod:`app.io.placements`, :func:`app.io.xsens.trial.load_device_mapping`) assume a
shape: ``mounting_deg = 5`` or ``"abc"``, ``origin_weights = "ab"``, ``order = 5``, ``placement = 5``,
``sensors = 5`` or a ``[sensors]`` table, ``along = "x"`` used to end in a ``TypeError`` (exit 3), and a
NaN mounting or a zero ``local`` axis was only met later, blaming the motion file.  Each check
names the file and the key (with the sensor) and runs before anything is built from the values.
"""

from __future__ import annotations

import math
import numbers

from app.io.errors import MotionFileError, short_quote
from app.io.safe_names import check_sensor_names

AXES = ("x", "y", "z")
MAX_MOUNTING_DEG = 360.0


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _numbers(path, where: str, value, n: int | None = None) -> list[float]:
    """A flat list of finite numbers (of length ``n`` when given)."""
    if not isinstance(value, list) or not all(_real(v) for v in value) or (n is not None and len(value) != n):
        count = f"{n} " if n else ""
        raise MotionFileError(path, f"{where} must be a list of {count}finite numbers, not {short_quote(value)}")
    return [float(v) for v in value]


def _names(path, where: str, value) -> None:
    if isinstance(value, str):
        return
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise MotionFileError(path, f"{where} must be a marker name or a list of marker names")


def _table(path, where: str, value) -> dict:
    if not isinstance(value, dict):
        raise MotionFileError(path, f"{where} must be a table, not {short_quote(value)}")
    return value


def _sensor_list(path, data: dict) -> list[dict]:
    entries = data.get("sensors", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise MotionFileError(path, "sensors must be a list of [[sensors]] tables (not a value or one [sensors] table)")
    return entries


def _axis(path, where: str, rule, kind: str) -> None:
    if rule is None:
        return  # the reader says which key is missing
    _table(path, where, rule)
    if rule.get("axis") not in AXES:
        raise MotionFileError(path, f"{where}.axis must be \"x\", \"y\" or \"z\", not {short_quote(rule.get('axis'))}")
    if kind == "markers":
        for key in ("from", "to"):
            if key in rule:
                _names(path, f"{where}.{key}", rule[key])
    elif "local" in rule:
        local = _numbers(path, f"{where}.local", rule["local"], 3)
        if not any(local):
            raise MotionFileError(path, f"{where}.local is the zero vector; it gives no direction")


def check_placement_file(path, data: dict) -> None:
    """Raise :class:`MotionFileError` naming ``path`` and the key of the first value of a wrong type or range."""
    meta = _table(path, "[placement]", data.get("placement", {}))
    kind = meta.get("kind")
    if "name" in meta and not isinstance(meta["name"], str):
        raise MotionFileError(path, "[placement] name must be a text")
    entries = _sensor_list(path, data)
    check_sensor_names(path, [e.get("name") for e in entries], "sensor")
    for entry in entries:
        where = f"sensor {short_quote(entry['name'])}"
        if "mounting_deg" in entry:
            angles = _numbers(path, f"{where}: mounting_deg", entry["mounting_deg"], 3)
            if any(abs(a) > MAX_MOUNTING_DEG for a in angles):
                raise MotionFileError(path, f"{where}: mounting_deg angles must lie within ±{MAX_MOUNTING_DEG:g}°")
        for key in ("limb", "bone", "frame_bone"):
            if key in entry and not isinstance(entry[key], str):
                raise MotionFileError(path, f"{where}: {key} must be a text, not {short_quote(entry[key])}")
        if "origin" in entry:
            _names(path, f"{where} origin", entry["origin"])
        if "origin_weights" in entry:
            weights = _numbers(path, f"{where}: origin_weights", entry["origin_weights"])
            if any(w < 0 for w in weights):
                raise MotionFileError(path, f"{where}: origin_weights must not be negative")
        if "along" in entry and kind == "bones" and not (_real(entry["along"]) and 0 <= entry["along"] <= 1):
            raise MotionFileError(path, f"{where}: along must be a number from 0 to 1 (the place along the bone), "
                                        f"not {short_quote(entry['along'])}")
        for side in ("primary", "secondary"):
            _axis(path, f"{where} {side}", entry.get(side), kind)
    order = meta.get("order")
    if order is not None:
        if not isinstance(order, list) or not all(isinstance(n, str) for n in order):
            raise MotionFileError(path, "[placement] order must be a list of sensor names")
        if len(set(order)) != len(order):
            raise MotionFileError(path, "[placement] order names a sensor twice")


def check_mapping_file(path, data: dict) -> None:
    """Raise :class:`MotionFileError` naming ``path`` when ``sensors`` is not a list of tables whose
    ``device_id`` and ``name`` are texts (or a whole-number id) and the names clean and distinct."""
    entries = _sensor_list(path, data)
    for k, entry in enumerate(entries, start=1):
        did = entry.get("device_id")
        if did is not None and not isinstance(did, (str, int)) or isinstance(did, bool):
            raise MotionFileError(path, f"sensor entry {k}: device_id must be a text, not {short_quote(did)}")
        if "name" in entry and not isinstance(entry["name"], str):
            raise MotionFileError(path, f"sensor entry {k}: name must be a text, not {short_quote(entry['name'])}")
    # two units on one place are reported by the mapping's users (duplicates_message), not here
    check_sensor_names(path, [e["name"] for e in entries if "name" in e], "sensor name", unique=False)
    check_sensor_names(path, [str(e["device_id"]) for e in entries if "device_id" in e], "device_id", unique=False)
