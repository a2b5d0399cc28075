"""Device id -> body place mappings of a live Xbus bus: check, apply from a file, write to a file.

The file format is the project's device mapping (``resources/devices/*.toml``,
read by :func:`app.io.xsens.trial.load_device_mapping`): one ``[[sensors]]``
table per unit with ``device_id`` and ``name``.  The places a live bus can take
are the paper's five (:data:`app.core.placements.PAPER_SENSORS`); a unit
without a place keeps its device id as name.  Errors that reach a user are
:class:`~app.io.errors.MotionFileError` naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path

from app.core.placements import PAPER_SENSORS
from app.io.atomic import write_text_atomic
from app.io.errors import MotionFileError
from app.io.xsens.trial import load_device_mapping

PLACES = PAPER_SENSORS


def duplicate_places(mapping: dict[str, str]) -> list[str]:
    """Places given to more than one device, in the order of :data:`PLACES` (then others)."""
    values = list(mapping.values())
    twice = {place for place in values if values.count(place) > 1}
    return [p for p in PLACES if p in twice] + sorted(twice - set(PLACES))


def duplicates_message(mapping: dict[str, str]) -> str:
    """A sentence naming the devices that share a place, or ``""`` when every place is used once."""
    parts = []
    for place in duplicate_places(mapping):
        ids = [did for did, p in mapping.items() if p == place]
        parts.append(f"{place.replace('_', ' ')} is given to {' and '.join(ids)}")
    return ("; ".join(parts) + ": every body place can hold one sensor only") if parts else ""


def valid_mapping(mapping, device_ids) -> bool:
    """Whether ``mapping`` (e.g. a remembered one) fits the devices: known ids and places, no place twice."""
    return (isinstance(mapping, dict) and set(mapping) <= set(device_ids)
            and all(isinstance(p, str) and p in PLACES for p in mapping.values())
            and not duplicate_places(mapping))


def mapping_from_file(path, device_ids, current: dict[str, str] | None = None) -> dict[str, str]:
    """The places of ``device_ids`` after reading the mapping file ``path``.

    Parameters
    ----------
    path : str or Path
        A device mapping TOML file.
    device_ids : sequence of str
        The connected devices (``"00300A10"``).
    current : dict, optional
        Places of devices the file does not list (kept).

    Raises
    ------
    MotionFileError
        The file cannot be read, names a place that is not one of :data:`PLACES`,
        lists none of the connected devices, or gives one place twice.
    """
    path = Path(path)
    loaded = load_device_mapping(path)
    ids = [str(d).upper() for d in device_ids]
    unknown = {did: place for did, place in loaded.items() if place not in PLACES}
    if unknown:
        did, place = next(iter(unknown.items()))
        raise MotionFileError(path, f"device {did} has the place {place!r}, which is not one of "
                                    f"{', '.join(PLACES)}")
    if not set(loaded) & set(ids):
        raise MotionFileError(path, f"lists none of the connected devices ({', '.join(ids)}); it is for "
                                    f"{', '.join(loaded)}")
    mapping = {did: place for did, place in (current or {}).items() if did in ids and did not in loaded}
    mapping.update({did: place for did, place in loaded.items() if did in ids})
    mapping = {did: mapping[did] for did in ids if did in mapping}  # bus order
    problem = duplicates_message(mapping)
    if problem:
        raise MotionFileError(path, problem)
    return mapping


def device_mapping_toml(mapping: dict[str, str], title: str = "xmodal live capture") -> str:
    """``mapping`` as the text of a device mapping file."""
    lines = ["# Xsens MTx units of a live capture (xmodal): device id -> body place", "",
             "[device]", f"name = {json.dumps(title)}"]  # a JSON string is a valid TOML basic string
    for did, place in mapping.items():
        lines += ["", "[[sensors]]", f"device_id = {json.dumps(str(did).upper())}", f"name = {json.dumps(place)}"]
    return "\n".join(lines) + "\n"


def write_device_mapping(path, mapping: dict[str, str], title: str = "xmodal live capture") -> Path:
    """Write ``mapping`` to ``path`` (read back by :func:`~app.io.xsens.trial.load_device_mapping`)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, device_mapping_toml(mapping, title))
    except OSError as exc:
        raise MotionFileError(path, f"the device mapping cannot be written ({exc.strerror or exc})") from None
    return path
