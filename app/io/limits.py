"""One validation layer for numbers from outside: file headers and parameters, TOML, JSON, URLs, arguments.

A value a file or a user states can size an allocation or a loop (a C3D
``ANALOG:RATE`` of 1e9 asks for 3.5 GB; ``POINT:RATE = 0.001`` resamples to six
million frames) or, when NaN or infinite, turn every later result into garbage.
Each check here is applied where the value enters, before anything is sized by
it, with a range that reflects physics and devices:

* rates: ``0 < r <= 10 kHz`` (:data:`MAX_RATE_HZ`; the fastest IMU and mocap
  systems the readers know sample at 1-2 kHz, analog channels of a C3D up to
  :data:`MAX_ANALOG_RATE_HZ`);
* durations and time spans: finite, positive, at most :data:`MAX_DURATION_S`;
* counts: whole numbers within a stated range;
* weights: finite.

Every refusal is an :class:`InvalidValue`: a :class:`MotionFileError` naming the
source (the file, or the argument such as ``--rate``) and the field.
"""

from __future__ import annotations

import math
import numbers

from app.io.errors import MotionFileError, short_quote

MAX_RATE_HZ = 10_000.0  # sensors and mocap: an IMU at 1-2 kHz, optical systems up to ~2 kHz
MAX_ANALOG_RATE_HZ = 200_000.0  # analog channels of a C3D (force plates, EMG): tens of kHz at most
MIN_FILE_RATE_HZ = 1.0  # a rate a recording states: below 1 Hz no mocap or IMU stream is meant (0.001 Hz
# would make a resampled take a million times longer than it is)
MAX_DURATION_S = 7 * 24 * 3600.0  # a week: longer than any take, short enough to bound a loop
MAX_SEED = 2**32 - 1  # numpy's SeedSequence takes any non-negative int; a 32-bit range is enough


class InvalidValue(MotionFileError):
    """A value from outside is out of its range.

    Parameters
    ----------
    source : str or Path
        The file, or the command-line argument (``--rate``), or URL, that holds the value.
    field : str
        Which value (``POINT:RATE``, ``// Update Rate``, ``mounting_deg``...); empty for an argument.
    problem : str
        What is wrong with it.
    """

    def __init__(self, source, field: str, value, problem: str):
        self.field = field
        shown = repr(value) if isinstance(value, numbers.Real) and not isinstance(value, bool) else short_quote(value)
        stated = f"{field} = {shown[:40]}" if field else shown[:40]
        super().__init__(source, f"{stated} {problem}")


def _number(value, source, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
        raise InvalidValue(source, field, value, "is not a number")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidValue(source, field, value, "is not a number") from None


def check_real(value, source, field: str = "", *, low: float = -math.inf, high: float = math.inf,
               low_open: bool = False) -> float:
    """``value`` as a finite float within ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    number = _number(value, source, field)
    if not math.isfinite(number):
        raise InvalidValue(source, field, value, "is not finite")
    if number < low or (low_open and number <= low) or number > high:
        left = "(" if low_open else "["
        raise InvalidValue(source, field, value, f"is outside {left}{low:g}, {high:g}]")
    return number


def check_rate(value, source, field: str = "", *, low: float = 0.0, high: float = MAX_RATE_HZ) -> float:
    """A sampling rate in Hz: finite, ``low < rate <= high`` (``low`` itself allowed when positive)."""
    number = _number(value, source, field)
    if not math.isfinite(number) or number <= 0 or number < low or number > high:
        bound = f"{low:g} Hz <= rate" if low > 0 else "0 < rate"
        raise InvalidValue(source, field, value, f"Hz is not a sampling rate ({bound} <= {high:g} Hz)")
    return number


def check_duration(value, source, field: str = "", *, high: float = MAX_DURATION_S,
                   allow_zero: bool = False) -> float:
    """A time span in seconds: finite, positive (or zero with ``allow_zero``), at most ``high``."""
    number = _number(value, source, field)
    if not math.isfinite(number) or number < 0 or (number == 0 and not allow_zero) or number > high:
        low = "0 <=" if allow_zero else "0 <"
        raise InvalidValue(source, field, value, f"s is not a duration ({low} seconds <= {high:g})")
    return number


def check_count(value, source, field: str = "", *, low: int = 0, high: int) -> int:
    """A whole number ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, str) and value.strip().lstrip("+-").isascii() and value.strip().lstrip("+-").isdigit():
            value = int(value)
        else:
            raise InvalidValue(source, field, value, "is not a whole number")
    if not low <= int(value) <= high:
        raise InvalidValue(source, field, value, f"is outside {low}..{high}")
    return int(value)


def check_weight(value, source, field: str = "", *, high: float = 1e6) -> float:
    """A weight: finite, ``0 <= value <= high``."""
    return check_real(value, source, field, low=0.0, high=high)
