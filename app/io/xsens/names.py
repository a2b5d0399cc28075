"""Sensor names: device ids and body places in Xsens files.

The project names a sensor by its body place in snake case (``"hip"``,
``"left_lower_leg"``...).  Xsens tools use other spellings: MVN segment
labels (``"LeftLowerLeg"``, ``"RightForeArm"``), DOT file-name tags
(``"LTibia"``, ``"Pelvis"``).  :func:`body_place` translates the ones it
knows and snake-cases the rest.
"""

from __future__ import annotations

import re
from pathlib import Path

_DEVICE_SUFFIX = re.compile(r"_([0-9A-Fa-f]{8})$")
_DEVICE_HEADER = re.compile(r"^device\s*(?:id)?$", re.IGNORECASE)

# Anatomical and MVN spellings -> the project's body places.
_ALIASES = {
    "pelvis": "hip",
    "hip": "hip",
    "sternum": "chest",
    "t8": "chest",
    "forearm": "lower_arm",
    "upperarm": "upper_arm",
    "upperleg": "upper_leg",
    "lowerleg": "lower_leg",
    "femur": "upper_leg",
    "thigh": "upper_leg",
    "tibia": "lower_leg",
    "shank": "lower_leg",
    "uparm": "upper_arm",
    "lowarm": "lower_arm",
    "upleg": "upper_leg",
    "lowleg": "lower_leg",
}
_SIDES = {"left": "left", "right": "right", "l": "left", "r": "right"}


def device_id_from_filename(path: Path) -> str | None:
    """The 8-hex-digit Xsens device id at the end of a file stem
    (``S02-Trial-Walk-1-000_00B40B91.txt`` -> ``"00B40B91"``)."""
    match = _DEVICE_SUFFIX.search(Path(path).stem)
    return match.group(1).upper() if match else None


def device_id_from_header(header: dict[str, str]) -> str | None:
    """A device id stated in a header (``// Device ID: 00B40B91``)."""
    for key, value in header.items():
        if _DEVICE_HEADER.match(key) and re.fullmatch(r"[0-9A-Fa-f]{8}", value.strip()):
            return value.strip().upper()
    return None


def body_place(label: str) -> str:
    """Project body place for an Xsens label.

    ``"Pelvis"`` -> ``"hip"``, ``"LeftForeArm"`` -> ``"left_lower_arm"``,
    ``"LTibia"`` -> ``"left_lower_leg"``, ``"R_UpLeg"`` -> ``"right_upper_leg"``;
    unknown labels are returned in snake case (``"RightShoulder"`` ->
    ``"right_shoulder"``).
    """
    compact = re.sub(r"[^a-z0-9]", "", label.lower())
    if compact in _ALIASES:
        return _ALIASES[compact]
    for prefix in ("left", "right", "l", "r"):
        rest = compact[len(prefix):]
        if compact.startswith(prefix) and rest in _ALIASES:
            return f"{_SIDES[prefix]}_{_ALIASES[rest]}"
    snake = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", label.strip())
    return re.sub(r"[^a-z0-9]+", "_", snake.lower()).strip("_") or label
