"""The numbers of every subcommand's options checked in one place, before the command runs.

argparse checks the type (``--rate abc``); the ranges come from
:mod:`app.io.limits`, so ``--rate 0``, ``--duration nan``, ``--top -3`` or
``-k 10**12`` are refused with one line naming the option before anything is
sized or looped by them.  Rules are keyed by the option's ``dest``; an option
whose value is not a number there (``query --level`` is a flag) is left alone.
"""

from __future__ import annotations

import argparse
import numbers
from functools import partial

from app.io.limits import MAX_SEED, MIN_FILE_RATE_HZ, check_count, check_duration, check_rate, check_real, check_weight

MAX_K = 100_000  # documents or excerpts asked for; a library is bounded far below what memory allows for k

RULES = {
    "rate": partial(check_rate, low=MIN_FILE_RATE_HZ),  # 1e-300 Hz overflowed a resampling's frame count
    "duration": check_duration,
    "window": partial(check_duration, high=3600.0),
    "step": partial(check_duration, high=3600.0),
    "speed": partial(check_real, low=0.0, high=1000.0, low_open=True),
    "level": partial(check_duration, high=3600.0, allow_zero=True),
    "max_lag": partial(check_duration, high=3600.0, allow_zero=True),
    "top": partial(check_count, low=1, high=MAX_K),
    "k": partial(check_count, low=1, high=MAX_K),
    "workers": partial(check_count, low=1, high=1024),
    "seed": partial(check_count, low=0, high=MAX_SEED),
    "band": partial(check_count, low=0, high=10_000_000),
    "feedback": partial(check_count, low=0, high=MAX_K),
    "feedback_weight": check_weight,
    "mounting_deg": partial(check_real, low=0.0, high=180.0),
    "mounting_cm": partial(check_real, low=0.0, high=100.0),
    "limit_per_class": partial(check_count, low=1, high=10_000_000),
    "sensors": partial(check_count, low=1, high=32),
    "baud": partial(check_count, low=1, high=16_000_000),
    "corrupt": partial(check_real, low=0.0, high=1.0),
    "lose": partial(check_real, low=0.0, high=1.0),
}


def option_name(parser: argparse.ArgumentParser | None, dest: str) -> str:
    """``--feedback-weight`` for ``feedback_weight`` (``-k`` for ``k``)."""
    return f"-{dest}" if len(dest) == 1 else "--" + dest.replace("_", "-")


def check_arguments(args: argparse.Namespace) -> None:
    """Raise :class:`app.io.limits.InvalidValue` naming the first option out of its range."""
    for dest, rule in RULES.items():
        value = getattr(args, dest, None)
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            rule(value, option_name(None, dest))
