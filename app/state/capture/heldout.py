"""Held-out material for the live rejection: demo performers not in the library, with the truth per update.

A :class:`HeldOutTake` is one demo performer (a body and noise seed the
library's clips do not use) playing movements in order, each starting and
ending with standing still (:func:`app.core.demo.generate_take`), as a device
would deliver them (5 units at 100 Hz).  :func:`update_truth` says what each
0.5 s update of the live ranking should answer:

* ``standing`` -- the newest frame lies outside every movement's active part
  (the standing before, after and between movements);
* ``between`` -- inside a movement played *between* motions (walking from one
  exercise to the next, when walk is not a library class);
* ``unknown`` -- inside a motion the library does not hold;
* ``known`` -- inside a library class's motion at least ``grace_s`` (0.5 s) after
  it started (the first half second is not scored: the window still holds the
  movement before it).

:func:`calibrate_on_demo` makes the :class:`~app.state.capture.rejection.Rejection`
of a library from such takes (its standing, between and unknown updates): the
thresholds are *computed* from the library and fixed seeds (:data:`CALIBRATION_SEEDS`),
so the same library always gets the same thresholds; nothing is stored.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from app.core.placements import PAPER_SENSORS
from app.state.capture.rejection import FALSE_ALARM, Rejection, calibrate_thresholds

#: Demo performer seeds the thresholds are calibrated on (the library's demo clips use 1..6 and 101..106,
#: the demo device 0); the benchmark measures on others (benchmarks/bench_live_rejection.py).
CALIBRATION_SEEDS = (21, 22, 23)
DEMO_CLASSES = ("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick")
RATE = 100.0  # Hz, the demo device's


@dataclass(frozen=True)
class HeldOutTake:
    """A performer's take as device samples: ``acc`` (n, 5, 3), ``quat`` (n, 5, 4) at ``rate`` Hz, and its
    movements as (label, active start s, active stop s)."""

    seed: int
    acc: np.ndarray
    quat: np.ndarray
    rate: float
    movements: tuple


@lru_cache(maxsize=16)
def make_take(seed: int, classes: tuple, seconds: float = 7.0) -> HeldOutTake:
    """Performer ``seed`` playing ``classes`` in order, ``seconds`` each (standing still at both ends of each)."""
    from app.core.demo import generate_take, make_body, make_movement
    from app.io.mtx.signals import signals_from_recording

    body = make_body(1.0, seed=seed)
    movements = [make_movement(c, body, seconds, seed=seed * 31 + k) for k, c in enumerate(classes)]
    take = generate_take(movements, body=body, seed=seed, rate=RATE)
    signals = signals_from_recording(take.inertial, RATE, len(PAPER_SENSORS), noise=None)
    spans = tuple((s.label, s.active_start_s, s.active_stop_s) for s in take.segments)
    return HeldOutTake(seed, signals.acc, signals.quat, RATE, spans)


def update_truth(take: HeldOutTake, t: float, known, between=(), grace_s: float = 0.5) -> tuple[str, str] | None:
    """(kind, label) of the update whose newest frame is at ``t`` s; None in a known motion's first ``grace_s``."""
    for label, start, stop in take.movements:
        if start <= t <= stop:
            if label in between:
                return "between", label
            if label not in known:
                return "unknown", label
            return None if t < start + grace_s else ("known", label)
    return "standing", ""


def run_take(recognizer, take: HeldOutTake, chunk: int = 10):
    """The rankings of ``take`` fed to ``recognizer`` (a fresh LiveRecognizer on ``PAPER_SENSORS`` units) in
    device blocks of ``chunk`` samples."""
    keep = [PAPER_SENSORS.index(s) for s in recognizer.sensors]
    rankings = []
    for s in range(0, len(take.acc), chunk):
        c = np.arange(s, min(s + chunk, len(take.acc)))
        rankings += recognizer.feed(c, take.acc[c][:, keep], take.quat[c][:, keep])
    return rankings


def takes_for(labels, seeds) -> list[HeldOutTake]:
    """Per seed, one take of the demo classes the library holds, with the others (not in it) and walking
    between them: the library's classes, each followed by walk, then the demo classes it lacks."""
    known = [c for c in DEMO_CLASSES if c in labels and c != "walk"]
    unknown = [c for c in DEMO_CLASSES if c not in labels and c != "walk"]
    order = []
    for c in known:
        order += [c, "walk"]
    order += unknown or []
    if "walk" in labels:
        order.append("walk")
    return [make_take(int(seed), tuple(order)) for seed in seeds]


def calibrate_on_demo(make_recognizer, labels, *, seeds=CALIBRATION_SEEDS, false_alarm: float = FALSE_ALARM,
                      exclude=()) -> Rejection:
    """The thresholds of a library (``labels``: its classes) from demo performers ``seeds``.

    ``make_recognizer()`` returns a fresh recogniser of the library (the device's units on the paper's places).
    Negative updates: standing still, walking between motions (when walk is not a library class) and the demo
    classes the library does not hold, except ``exclude`` (kept out, e.g. to measure them as never seen).
    """
    labels = sorted(set(labels))
    between = () if "walk" in labels else ("walk",)
    negatives, rest = {c: [] for c in labels}, []
    for take in takes_for(labels, seeds):
        take = _without(take, exclude)
        for ranking in run_take(make_recognizer(), take):
            truth = update_truth(take, ranking.stream_s, labels, between)
            if truth is None or truth[0] == "known" or truth[1] in exclude:
                continue
            scores = dict(ranking.classes)
            for c in labels:
                negatives[c].append(scores.get(c, np.inf))
            rest.append(ranking.rest)
    unknown = [c for c in DEMO_CLASSES if c not in labels and c != "walk" and c not in exclude]
    source = (f"demo performers {', '.join(map(str, seeds))}: standing"
              + (", walking between motions" if between else "")
              + (f", motions not in the library ({', '.join(unknown)})" if unknown else ""))
    return calibrate_thresholds(negatives, false_alarm, source, rest=rest)


def _without(take: HeldOutTake, exclude) -> HeldOutTake:
    """``take`` cut before its first movement of a class in ``exclude`` (kept out of the calibration)."""
    stops = [start for label, start, _stop in take.movements if label in exclude]
    if not stops:
        return take
    n = int(min(stops) * take.rate)
    return HeldOutTake(take.seed, take.acc[:n], take.quat[:n], take.rate,
                       tuple(m for m in take.movements if m[1] < min(stops)))
