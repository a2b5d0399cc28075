""""Nothing known": per-class thresholds on the live ranking's cost, chosen to hold a false-alarm rate.

The live ranking always has a best class, even while the performer stands
still or does something the library does not hold.  As SPRING reports a match
only under a threshold ε, :class:`Rejection` names a class only when its best
snippet's cost per frame is under that class's threshold; otherwise the answer
is "nothing known" (:class:`Decision` with ``label`` None).

The thresholds come from *negative* updates of held-out material (standing
still, walking or moving between motions, motions the library does not hold:
:mod:`app.state.capture.heldout`), never from the library's own clips:
:func:`calibrate_thresholds` puts every class's threshold at the same quantile
``q`` of that class's costs over the negative updates and takes the largest
``q`` for which at most ``false_alarm`` of those updates name any class.  A class
whose negatives come close to it (say walk, when the performer walks between
motions) gets a tighter threshold than one that nothing else resembles.

The cost is not a probability: the read-outs show it beside its threshold,
never as a confidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The label of the library's standing-still snippets (the start and end of every clip): a reference the
#: live ranking compares with, never a class it names (``RecognitionSettings.rest``).
REST = "(standing still)"
#: The false-alarm rate the thresholds hold on their calibration material (share of negative updates).
FALSE_ALARM = 0.05


@dataclass(frozen=True)
class Rejection:
    """Per-class thresholds on the cost per snippet frame and what they were calibrated on.

    Attributes
    ----------
    thresholds : dict of str to float
        Class -> cost per frame under which it is named (a class not listed is never named).
    false_alarm : float
        The target: share of negative updates allowed to name a class.
    measured : float
        The share that does, on the calibration material.
    updates : int
        Negative updates calibrated on.
    source : str
        What the calibration material was (seeds, classes), for the read-outs and reports.
    """

    thresholds: dict
    false_alarm: float
    measured: float
    updates: int
    source: str

    def decide(self, classes, rest: float = float("inf")) -> "Decision":
        """The decision for a ranking's ``classes`` ((label, cost) pairs, best first); nothing known as well
        when the library's standing still matches better (``rest``: its cost) than every class."""
        under = [(cost / self.thresholds[label], cost, label) for label, cost in classes
                 if label in self.thresholds and cost < self.thresholds[label]]
        if under and classes and classes[0][1] < rest:
            _ratio, cost, label = min(under)  # furthest under its threshold; unbounded ones (ratio 0) by cost
            return Decision(label, label, float(cost), float(self.thresholds[label]))
        if not classes:
            return Decision(None, None, float("nan"), float("nan"))
        best, cost = classes[0]
        # under its threshold, but the standing-still reference matched better: say so, not "cost > threshold"
        standing = float(rest) if under and rest <= cost else float("nan")
        return Decision(None, best, float(cost), float(self.thresholds.get(best, float("nan"))), standing)


@dataclass(frozen=True)
class Decision:
    """What one update says: ``label`` the class named, or None ("nothing known").

    ``best``/``cost``/``threshold``: the class the decision rests on (the named one, or the
    best-ranked one when nothing is known), its cost per frame and its threshold; ``standing``: the
    standing-still reference's cost when it, not the threshold, made the update "nothing known" (else NaN).
    """

    label: str | None
    best: str | None
    cost: float
    threshold: float
    standing: float = float("nan")

    @property
    def known(self) -> bool:
        return self.label is not None

    def text(self) -> str:
        """One line: ``squat (cost 0.81 < threshold 1.2)`` or
        ``nothing known (best: squat, cost 1.9 > threshold 1.2)``."""
        if self.label is not None and not np.isfinite(self.threshold):
            return f"{self.label} (cost {self.cost:.3g}; no threshold: only standing still is rejected)"
        if self.label is not None:
            return f"{self.label} (cost {self.cost:.3g} < threshold {self.threshold:.3g})"
        if self.best is None:
            return "nothing known (no match yet)"
        if np.isfinite(self.standing):
            return (f"nothing known (standing still, cost {self.standing:.3g}, matches better than {self.best}, "
                    f"cost {self.cost:.3g} < threshold {self.threshold:.3g})")
        return f"nothing known (best: {self.best}, cost {self.cost:.3g} > threshold {self.threshold:.3g})"


def calibrate_thresholds(negatives: dict, false_alarm: float = FALSE_ALARM, source: str = "",
                         levels: int = 400, rest=None) -> Rejection:
    """Thresholds from the costs of negative updates (none of them should name a class).

    Parameters
    ----------
    negatives : dict of str to (U,) array
        Per class, its best cost per frame at each of the same U negative updates (inf: no match).
    false_alarm : float
        Largest share of the U updates allowed to name a class.
    levels : int
        Quantile levels tried in [0, 1].
    rest : (U,) array, optional
        The standing-still reference's cost at each update: an update it beats every class at names none.

    Raises
    ------
    ValueError
        No classes or no negative updates.
    """
    labels = sorted(negatives)
    if not labels:
        raise ValueError("no classes to calibrate")
    costs = np.column_stack([np.asarray(negatives[c], dtype=np.float64) for c in labels])  # (U, C)
    if not len(costs):
        raise ValueError("no negative updates to calibrate on")
    finite = np.where(np.isfinite(costs), costs, np.finfo(np.float64).max)
    open_ = np.ones(len(costs), bool) if rest is None else finite.min(axis=1) < np.asarray(rest, dtype=np.float64)

    def at(q: float) -> tuple[np.ndarray, float]:
        thresholds = np.quantile(finite, q, axis=0, method="lower")
        return thresholds, float(((finite < thresholds).any(axis=1) & open_).mean())

    best_q, (best, rate) = 0.0, at(0.0)  # q = 0: the smallest negative cost, which no update is under
    for q in np.linspace(0.0, 1.0, levels + 1)[1:]:
        thresholds, measured = at(float(q))
        if measured > false_alarm:
            break  # the rate only grows with q
        best_q, best, rate = float(q), thresholds, measured
    else:  # even every negative's cost as threshold holds the rate (the standing reference rejects them):
        best = np.full(len(labels), np.inf)  # nothing bounds the thresholds; only standing still is rejected
        rate = float(open_.mean())
    return Rejection({c: float(t) for c, t in zip(labels, best)}, float(false_alarm), rate, len(costs),
                     source or f"{len(costs)} negative updates (quantile {best_q:.4f})")
