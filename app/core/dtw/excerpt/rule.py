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
the path (every cell weight 1).  ``"normalized"`` (the default): Sakoe and
Chiba's symmetric weights, a cell entered diagonally (and the match's first
cell) counts twice, one entered horizontally or vertically once, so the weights
of a path from ``(0, s)`` to ``(n - 1, e)`` sum to ``n + L`` with ``L = e - s + 1``
the matched document frames, whatever the path; the cost is the weighted sum
divided by ``n + L``, a mean cost per frame of query and excerpt.  For each end
the path is the one of least weighted sum (a proper DP), and its ``n + L``
divides it: a long match is no longer dearer than a short one for being long.
"""

from __future__ import annotations

from dataclasses import dataclass

COSTS = ("normalized", "accumulated")
TEMPOS = (2, 3)


@dataclass(frozen=True)
class ExcerptRule:
    """The tempo range (``tempo``: the largest speed ratio, 2 or 3) and the cost (:data:`COSTS`) of a match."""

    tempo: int = 3
    cost: str = "normalized"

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
