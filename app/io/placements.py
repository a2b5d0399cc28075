"""Read sensor-placement TOML files (``resources/placements/*.toml``).

The format is documented at the top of ``resources/placements/hdm05_markers.toml``
(marker-based) and ``hdm05_bones.toml`` (bone-based).  Errors name the file,
the sensor and the key.
"""

from __future__ import annotations

from pathlib import Path

from app.core.placements import AxisRule, BonePlacement, MarkerPlacement, PlacementSet, mounting_quaternion
from app.io.errors import MotionFileError, read_toml
from app.io.toml_schema import check_placement_file
from app.paths import resource

BUILT_IN = {"markers": "hdm05_markers.toml", "bones": "hdm05_bones.toml"}


def _strings(value, where: str, path) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise MotionFileError(path, f"{where} must be a marker name or a list of marker names")
    return tuple(value)


def _axis_rule(table, where: str, path, kind: str) -> AxisRule:
    if not isinstance(table, dict) or "axis" not in table:
        raise MotionFileError(path, f"{where} needs a table like {{ axis = \"x\", ... }}")
    try:
        if kind == "markers":
            return AxisRule(table["axis"], _strings(table["from"], f"{where}.from", path),
                            _strings(table["to"], f"{where}.to", path))
        if "along" in table:
            if table["along"] != "bone":
                raise MotionFileError(path, f"{where}.along must be \"bone\"")
            return AxisRule(table["axis"], (), ("bone",))
        local = [float(v) for v in table["local"]]
        if len(local) != 3:
            raise MotionFileError(path, f"{where}.local must have three numbers")
        return AxisRule(table["axis"], (), tuple(local))
    except KeyError as exc:
        raise MotionFileError(path, f"{where} is missing the key {exc.args[0]!r}") from None
    except (ValueError, TypeError) as exc:
        raise MotionFileError(path, f"{where}: {exc}") from None


def _sensor(entry: dict, kind: str, path) -> MarkerPlacement | BonePlacement:
    name = entry.get("name")
    if not isinstance(name, str):
        raise MotionFileError(path, "every [[sensors]] entry needs a name")
    where = f"sensor {name!r}"
    mounting = entry.get("mounting_deg", [0.0, 0.0, 0.0])
    if len(mounting) != 3:
        raise MotionFileError(path, f"{where}: mounting_deg must have three angles")
    quat = tuple(float(v) for v in mounting_quaternion(mounting))
    primary = _axis_rule(entry.get("primary"), f"{where} primary", path, kind)
    secondary = _axis_rule(entry.get("secondary"), f"{where} secondary", path, kind)
    if primary.axis == secondary.axis:
        raise MotionFileError(path, f"{where}: primary and secondary must name different axes")
    limb = str(entry.get("limb", ""))
    if kind == "markers":
        origin = _strings(entry.get("origin"), f"{where} origin", path)
        weights = tuple(float(w) for w in entry.get("origin_weights", []))
        if weights and (len(weights) != len(origin) or sum(weights) <= 0):
            raise MotionFileError(path, f"{where}: origin_weights must match origin and sum to more than 0")
        return MarkerPlacement(name, limb, origin, weights, primary, secondary, quat)
    if "bone" not in entry:
        raise MotionFileError(path, f"{where} needs a bone")
    return BonePlacement(name, limb, str(entry["bone"]), float(entry.get("along", 0.5)),
                         str(entry.get("frame_bone", entry["bone"])), primary, secondary, quat)


def read_placements(path: str | Path) -> PlacementSet:
    """Parse a placement TOML file into a :class:`PlacementSet`."""
    path = Path(path)
    data = read_toml(path, "the placement file")
    check_placement_file(path, data)  # types and ranges of every key, before anything is built
    meta = data.get("placement", {})
    kind = meta.get("kind")
    if kind not in ("markers", "bones"):
        raise MotionFileError(path, "[placement] kind must be \"markers\" or \"bones\"")
    entries = data.get("sensors", [])
    if not entries:
        raise MotionFileError(path, "no [[sensors]] entries")
    sensors = tuple(_sensor(e, kind, path) for e in entries)
    order = meta.get("order")
    if order:
        by_name = {s.name: s for s in sensors}
        missing = [n for n in order if n not in by_name]
        if missing:
            raise MotionFileError(path, f"order names sensors that are not defined: {missing}")
        sensors = tuple(by_name[n] for n in order)
    substitutes = meta.get("substitutes", {})
    if not isinstance(substitutes, dict) or not all(isinstance(v, str) for v in substitutes.values()):
        raise MotionFileError(path, "[placement] substitutes must be a table of marker = \"other marker\"")
    return PlacementSet(str(meta.get("name", path.stem)), kind, sensors, source=str(path),
                        substitutes=dict(substitutes))


def builtin_placements(kind: str) -> PlacementSet:
    """The paper's five sensors on the HDM05 markers (``"markers"``) or bones (``"bones"``)."""
    return read_placements(resource("placements", BUILT_IN[kind]))
