"""Online lazy neighbourhood graph (OLNG): candidate paths through the knowledge base, frame by frame.

After Tautges et al. 2011 (extending Krüger et al.'s lazy neighbourhood
graph).  At every input frame the K nearest knowledge-base frames are the
graph's new nodes.  A node ``j`` (knowledge-base row ``n_j``) continues a path
ending at the previous frame's node ``i`` when both lie in the same motion and
``0 <= n_j - n_i <= max_step``: the stored motion advanced by a small bounded
step, so a performance slower or up to ``max_step`` times faster than the
stored one still forms a path.  Among the possible predecessors the one with
the lowest path score is kept (dynamic programming, updated incrementally;
nothing is rebuilt).

Lazy successors: the best paths are also extended by the frames that follow
their end in the knowledge base even when the search did not return them
(their distance is computed directly), so a path survives a frame where its
continuation just missed the K nearest.

Score of a path over the last ``horizon`` frames: its mean distance, where
frames before the path began count ``unmatched`` (a distance no good match
exceeds).  Path lengths are thus bounded above (older distances leave the
ring) and a young path cannot beat an old one by luck.  Everything is causal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathState:
    """The candidates after one input frame, best first.

    Attributes
    ----------
    rows : (C,) int
        Knowledge-base row each path ends at.
    score : (C,) float
        Path score (mean distance over the horizon, see the module docstring).
    distance : (C,) float
        Distance of the newest frame.
    length : (C,) int
        Frames the path has been followed (capped at the horizon).
    matched : (C,) float
        Mean distance over the frames the path has been followed (no
        ``unmatched`` charge): how close the stored motion is to the input.
    """

    rows: np.ndarray
    score: np.ndarray
    distance: np.ndarray
    length: np.ndarray
    matched: np.ndarray


class LazyNeighbourhoodGraph:
    """Incremental OLNG over a knowledge base's rows.

    Parameters
    ----------
    motion : (N,) int
        Motion id of each knowledge-base row (rows of one motion are consecutive).
    max_step : int
        Largest knowledge-base advance between consecutive input frames.
    horizon : int
        Frames a path score looks back (the bound on path length).
    unmatched : float
        Distance charged for frames before a path began.
    successors : int
        Paths whose lazy successors are added each frame.
    """

    def __init__(self, motion: np.ndarray, max_step: int = 3, horizon: int = 30, unmatched: float = 1.0,
                 successors: int = 8):
        self.motion = np.asarray(motion)
        self.max_step, self.horizon = int(max_step), int(horizon)
        self.unmatched, self.successors = float(unmatched), int(successors)
        self.reset()

    def reset(self) -> None:
        self._rows = np.zeros(0, dtype=np.int64)
        self._ring = np.zeros((0, self.horizon))  # newest distance last
        self._length = np.zeros(0, dtype=np.int64)

    def lazy_rows(self) -> np.ndarray:
        """Rows that continue the best current paths by 1..max_step frames within their motion."""
        if not len(self._rows):
            return np.zeros(0, dtype=np.int64)
        ends = self._rows[: self.successors]
        origin = np.repeat(ends, self.max_step)
        cand = origin + np.tile(np.arange(1, self.max_step + 1), len(ends))
        inside = cand < len(self.motion)
        cand, origin = cand[inside], origin[inside]
        same = self.motion[cand] == self.motion[origin]
        return cand[same]

    def update(self, rows: np.ndarray, distances: np.ndarray) -> PathState:
        """Add the candidates of a new input frame.

        Parameters
        ----------
        rows : (C,) int
            Knowledge-base rows (the K nearest plus :meth:`lazy_rows`; duplicates allowed).
        distances : (C,) float
            Their distances to the input's search vector.
        """
        rows, first = np.unique(np.asarray(rows, dtype=np.int64), return_index=True)
        distances = np.asarray(distances, dtype=float)[first]
        ring = np.full((len(rows), self.horizon), self.unmatched)
        length = np.zeros(len(rows), dtype=np.int64)
        if len(self._rows):
            step = rows[:, None] - self._rows[None, :]
            same_motion = self.motion[rows][:, None] == self.motion[self._rows][None, :]
            link = (step >= 0) & (step <= self.max_step) & same_motion
            prev_score = self._ring.sum(axis=1)
            cost = np.where(link, prev_score[None, :], np.inf)
            best = np.argmin(cost, axis=1)
            linked = np.isfinite(cost[np.arange(len(rows)), best])
            ring[linked] = self._ring[best[linked]]
            length[linked] = self._length[best[linked]]
        ring = np.roll(ring, -1, axis=1)
        ring[:, -1] = distances
        length = np.minimum(length + 1, self.horizon)
        score = ring.mean(axis=1)
        order = np.argsort(score, kind="stable")
        self._rows, self._ring, self._length = rows[order], ring[order], length[order]
        own = np.arange(self.horizon)[None, :] >= self.horizon - self._length[:, None]
        matched = (self._ring * own).sum(axis=1) / self._length
        return PathState(self._rows.copy(), score[order], distances[order], self._length.copy(), matched)
