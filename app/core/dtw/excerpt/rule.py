"""What an excerpt match is: the tempo range a path may take and the cost it is ranked by.

**Tempo.** Sakoe and Chiba's slope constraint with ``P = 1 / runs``: a warping
path takes at most ``runs`` horizontal (or vertical) steps in a row, and a
diagonal step before each such run (every composite step starts diagonally).
So a query of ``n`` frames matches between ``ceil(n / (runs + 1))`` and
``(runs + 1) (n - 1) + 1`` document frames: the motion performed up to
``runs + 1`` times faster or slower than the query.  ``tempo = 3`` (P = 1/2,
1/3x to 3x, the default) or ``tempo = 2`` (P = 1, 1/2x to 2x, the search before
issue 23).

**Cost.** ``"accumulated"``: the plain sum of the cell costs ``c(i, j)`` along
the path (every cell weight 1): a path pays one cell per query frame plus one
per horizontal step, so a long match is dearer than a short one.
``"per-frame"`` (the default): the mean cost per query frame, Sakoe and Chiba's
asymmetric weights: a cell entered horizontally counts zero times, so every
path pays exactly one cell per query frame (the weights sum to ``n`` whatever
the match's length) and the cost is that sum over ``n``.  The least sum for an
end is then also the least mean, so the DP's path is the best path by the
reported value, and nothing favours a short or a long match.
``"normalized"``: Sakoe and
Chiba's symmetric weights, a cell entered diagonally (and the match's first
cell) counts twice, one entered horizontally or vertically once, so the weights
of a path from ``(0, s)`` to ``(n - 1, e)`` sum to ``n + L`` with ``L = e - s + 1``
the matched document frames, whatever the path; the cost is the weighted sum
divided by ``n + L``, a mean cost per frame of query and excerpt.  For each end
the path is the one of least weighted sum (a proper DP), and its ``n + L``
divides it.  The least sum still favours fewer cells, a later start, so at the
tempo limit the start comes out late (docs/retrieval.md has the measurements).
"""

from __future__ import annotations

from dataclasses import dataclass

COSTS = ("per-frame", "normalized", "accumulated")
TEMPOS = (2, 3)


@dataclass(frozen=True)
class ExcerptRule:
    """The tempo range (``tempo``: the largest speed ratio, 2 or 3) and the cost (:data:`COSTS`) of a match."""

    tempo: int = 3
    cost: str = "per-frame"

    def __post_init__(self):
        if self.tempo not in TEMPOS:
            raise ValueError(f"excerpt tempo must be one of {', '.join(map(str, TEMPOS))} (the largest speed "
                             f"ratio of a match), not {self.tempo!r}")
        if self.cost not in COSTS:
            raise ValueError(f"excerpt cost must be {' or '.join(COSTS)}, not {self.cost!r}")

    @property
    def runs(self) -> int:
        """Horizontal or vertical steps allowed in a row (1 / P)."""
        return self.tempo - 1

    @property
    def weighted(self) -> bool:
        """Symmetric step weights (diagonal 2, horizontal and vertical 1), divided by ``n + L`` at the end."""
        return self.cost == "normalized"

    @property
    def free_horizontal(self) -> bool:
        """Horizontal steps cost nothing (one cell per query frame), divided by ``n`` at the end."""
        return self.cost == "per-frame"

    @property
    def mode(self) -> int:
        """The kernels' code of the cost: 0 accumulated, 1 normalised by n + L, 2 per query frame."""
        return {"accumulated": 0, "normalized": 1, "per-frame": 2}[self.cost]

    def frames(self, n: int) -> tuple[int, int]:
        """Shortest and longest excerpt, in document frames, that a query of ``n`` frames can match."""
        return -(-n // self.tempo), self.tempo * (n - 1) + 1

    def gap(self, n: int) -> int:
        """Hits of one document with fewer than this many frames between them are one hit (half the query)."""
        return max(1, n // 2)

    def describe(self) -> str:
        slow = f"1/{self.tempo}"
        return f"{self.cost} cost, tempo {slow}x to {self.tempo}x"


#: The rule before issue 23: P = 1, accumulated cost.
CLASSIC = ExcerptRule(tempo=2, cost="accumulated")
