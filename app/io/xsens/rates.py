"""Sampling rates stated by Xsens text exports (``// Update Rate: 100.0Hz``, ``OutputRate:,60Hz``, the
SampleTimeFine clock), read strictly and checked against :mod:`app.io.limits`.

The earlier pattern took the digits after a sign or an exponent (``1e300Hz`` read as 300 Hz,
``-100Hz`` as 100 Hz), and a SampleTimeFine that never advances divided by zero.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from app.io.limits import MIN_FILE_RATE_HZ, InvalidValue, check_rate

_NUMBER_HZ = re.compile(r"(?<![\w.])([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*Hz", re.IGNORECASE)


def header_rate(path: str | Path, field: str, text: str) -> float | None:
    """The rate in Hz a header value states (``"100.0Hz"``), ``None`` when it states none;
    :class:`InvalidValue` naming ``path`` and ``field`` when it is out of range (0, inf, -100, 1e300)."""
    match = _NUMBER_HZ.search(text or "")
    if match is None:
        return None
    return check_rate(match.group(1), path, field, low=MIN_FILE_RATE_HZ)


def sample_time_rate(path: str | Path, per_sample_ticks: np.ndarray, ticks_per_s: float) -> float:
    """The rate from SampleTimeFine ticks per sample (their median); :class:`InvalidValue` when the clock
    does not advance (constant SampleTimeFine) or gives a rate out of range."""
    median = float(np.median(per_sample_ticks))
    if not np.isfinite(median) or median <= 0:
        raise InvalidValue(path, "SampleTimeFine", median, "ticks per sample: the clock does not advance, so the "
                                                         "sampling rate is unknown (add an Update Rate header)")
    return check_rate(ticks_per_s / median, path, "the rate from SampleTimeFine", low=MIN_FILE_RATE_HZ)
