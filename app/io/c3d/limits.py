"""Ranges of the rates a C3D file states, checked before ezc3d or numpy size anything by them.

``ANALOG:RATE = 1e9`` makes ezc3d allocate millions of analog samples per frame (3.5 GB, then
``bad_alloc``); ``POINT:RATE = 0.001`` makes a 30 Hz resampling build six million frames; ``inf``
ends in an exception deep in the computation.  The ranges are those of :mod:`app.io.limits`.
"""

from __future__ import annotations

from pathlib import Path

from app.io.limits import MAX_ANALOG_RATE_HZ, MIN_FILE_RATE_HZ, check_rate, check_real


def _first(parameters: dict, group: str, name: str):
    values = parameters.get(group, {}).get(name)
    return values[0] if values else None


def check_c3d_rates(path: str | Path, parameters: dict, header_rate: float) -> None:
    """Raise :class:`app.io.limits.InvalidValue` naming ``path`` and the field of the first rate out of
    range: ``POINT:RATE`` (or the header's rate when the parameter is 0 or absent, as ezc3d does) and,
    when given, ``ANALOG:RATE`` (0 means no analog data)."""
    point_rate = _first(parameters, "POINT", "RATE")
    if point_rate not in (None, 0):
        check_rate(point_rate, path, "POINT:RATE", low=MIN_FILE_RATE_HZ)
    elif header_rate:
        check_rate(header_rate, path, "the header's frame rate", low=MIN_FILE_RATE_HZ)
    scale = _first(parameters, "POINT", "SCALE")
    if scale is not None:  # every integer coordinate is multiplied by it: inf would make them all inf
        check_real(scale, path, "POINT:SCALE", low=-1e6, high=1e6)
    analog_rate = _first(parameters, "ANALOG", "RATE")
    if analog_rate not in (None, 0):
        check_rate(analog_rate, path, "ANALOG:RATE", high=MAX_ANALOG_RATE_HZ)
