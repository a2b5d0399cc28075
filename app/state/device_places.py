"""Device places remembered between runs: which body place each Xsens unit (by device id) was given.

One key and one format for every part of the window that names units by place
(the capture panel's *Body places…*, the calibration's *Device places…* for
exports named by device id): ``device_places/<ID>-<ID>-…`` (the set of device
ids, upper case, sorted: the order of the units does not matter) holding a JSON
object ``{"<device id>": "<body place>"}``.  Earlier versions kept the capture
panel's places under ``capture/places/<ids>``; :func:`load_places` reads such an
entry once, moves it to the one key and removes the old one.

``settings`` is anything with ``value(key, default)``, ``setValue``,
``contains`` and ``remove`` (the window's ``QSettings``; a dict-backed stand-in
in tests), so this stays Qt-free.
"""

from __future__ import annotations

import json

PREFIX = "device_places/"
OLD_PREFIX = "capture/places/"  # read once and migrated by load_places


def _ids(device_ids) -> str:
    return "-".join(sorted(str(d).upper() for d in device_ids))


def places_key(device_ids) -> str:
    """The settings key of the places remembered for this set of device ids (order does not matter)."""
    return PREFIX + _ids(device_ids)


def _parse(raw) -> dict[str, str] | None:
    try:
        places = json.loads(raw) if isinstance(raw, str) and raw else None
    except json.JSONDecodeError:  # hand-edited or foreign: as if nothing were remembered
        return None
    if not isinstance(places, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in places.items()):
        return None
    return places


def load_places(settings, device_ids) -> dict[str, str] | None:
    """The places last saved for exactly this set of device ids (device id -> place), or None.

    An entry under the old capture key is moved to :func:`places_key` the first time it is read.
    """
    key = places_key(device_ids)
    if settings.contains(key):
        return _parse(settings.value(key, ""))
    old = OLD_PREFIX + _ids(device_ids)
    if not settings.contains(old):
        return None
    places = _parse(settings.value(old, ""))
    settings.remove(old)
    if places is not None:
        save_places(settings, device_ids, places)
    return places


def save_places(settings, device_ids, places: dict[str, str]) -> None:
    """Remember ``places`` (device id -> body place) for this set of device ids."""
    settings.setValue(places_key(device_ids), json.dumps(dict(places)))
