"""Ranges of the values an ``xmodalsim://`` URL can hold, checked before the simulator is built.

``rate=inf`` or ``1e9`` would size the simulated signals (and the time to make them) by the
value; ``motion=`` listing a class thousands of times builds a performance of that many
movements.  A refusal is a :class:`serial.SerialException` (what a port that cannot be opened
raises) carrying the one-line message of :class:`app.io.limits.InvalidValue`.
"""

from __future__ import annotations

from serial import SerialException

from app.io.limits import InvalidValue, MAX_RATE_HZ, check_count, check_rate

MAX_MOTIONS = 64  # classes in turn in one simulated performance


def check_url_values(url: str, *, sensors: int, rate: float, baud: int, motion: str) -> None:
    """Raise :class:`SerialException` naming the URL and the first value out of its range."""
    try:
        check_rate(rate, url, "rate", high=MAX_RATE_HZ)
        check_count(sensors, url, "sensors", low=1, high=32)
        check_count(baud, url, "baud", low=1, high=16_000_000)
        if motion:
            check_count(len(motion.split(",")), url, "motion (number of classes)", low=1, high=MAX_MOTIONS)
    except InvalidValue as exc:
        raise SerialException(str(exc)) from None
