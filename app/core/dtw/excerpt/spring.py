"""Streaming subsequence DTW against many templates (SPRING, Sakurai et al., ICDE 2007).

For a template ``q`` (n, d) and a stream ``x_0, x_1, ...``, the column of the
subsequence-DTW matrix at time ``t`` follows from the previous one in O(n d):
``D_t(0) = c(0, t)`` (a match may start at any sample; SPRING's star-padding)
and ``D_t(i) = c(i, t) + min(D_t(i-1), D_{t-1}(i-1), D_{t-1}(i))``.
``D_t(n-1)`` is the cost of the best match of the whole template ending at
``t``, and its start is carried along (ties as everywhere in
:mod:`app.core.dtw`).  Memory O(n) per template, no matter how long the
stream: the base for recognising a motion while it is performed.

:class:`StreamingMatcher` keeps one such column per library template and, for
the last ``history`` samples, each template's end cost and start, so
:meth:`StreamingMatcher.ranking` can rank classes over any recent window.
Costs are divided by the template length (a cost per template frame) so short
and long templates compete fairly.  The cell costs use the kernels'
arithmetic, so an end cost equals :func:`app.core.dtw.subsequence_dtw`'s bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from app.core.dtw.excerpt.scan import cell_cost
from app.core.dtw.pair.inputs import as_sequence, as_sequences


@njit(nogil=True, cache=True)
def spring_push(flat, offsets, column, starts, frames, t0, end_cost, end_start, ring):
    """Advance every template's column by ``frames`` (T, d); sample ``t0 + s`` is frame ``s``.

    ``column``/``starts`` (total rows,) hold each template's current column;
    ``end_cost``/``end_start`` (n_templates, ring) receive the end cost and the
    start of each sample at slot ``(t0 + s) % ring``.
    """
    n_templates = offsets.shape[0] - 1
    inf = np.inf
    for s in range(frames.shape[0]):
        slot = (t0 + s) % ring
        for k in range(n_templates):
            a, b = offsets[k], offsets[k + 1]
            q = flat[a:b]
            diag, diag_start = inf, 0  # D_{t-1}(i-1)
            up, up_start = inf, 0  # D_t(i-1)
            for i in range(b - a):
                left, left_start = column[a + i], starts[a + i]  # D_{t-1}(i), read before it is replaced
                c = cell_cost(q, i, frames, s)
                if i == 0:
                    value, first = c, t0 + s
                elif diag <= up and diag <= left:
                    value, first = c + diag, diag_start
                elif up <= left:
                    value, first = c + up, up_start
                else:
                    value, first = c + left, left_start
                column[a + i] = value
                starts[a + i] = first
                diag, diag_start = left, left_start
                up, up_start = value, first
            end_cost[k, slot] = up
            end_start[k, slot] = up_start


@dataclass(frozen=True)
class Recognition:
    """One class of the running ranking: its best template match in the window."""

    label: str
    score: float  # cost per template frame
    template: int
    start: int  # sample numbers of the stream, inclusive
    end: int


class StreamingMatcher:
    """SPRING columns for every template; push samples, ask for the ranking of recent windows.

    Parameters
    ----------
    templates : sequence of (n_k, d) arrays
    labels : sequence of str, one per template
    history : int
        Samples of end costs kept (the longest window :meth:`ranking` can look at).
    """

    def __init__(self, templates, labels, history: int = 300):
        seqs = as_sequences(templates, np.float64, "templates")
        self.labels = [str(x) for x in labels]
        if len(self.labels) != len(seqs):
            raise ValueError(f"{len(self.labels)} labels for {len(seqs)} templates")
        self.flat = np.ascontiguousarray(np.concatenate(seqs))
        self.offsets = np.cumsum([0] + [len(s) for s in seqs]).astype(np.int64)
        self.lengths = np.diff(self.offsets)
        self.d = self.flat.shape[1]
        self.history = int(history)
        self.column = np.full(len(self.flat), np.inf)
        self.starts = np.zeros(len(self.flat), dtype=np.int64)
        self.end_cost = np.full((len(seqs), self.history), np.inf)
        self.end_start = np.zeros((len(seqs), self.history), dtype=np.int64)
        self.samples = 0

    def push(self, frames) -> None:
        """Feed new samples (T, d) of the stream, in order."""
        frames = np.asarray(frames, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[0] == 0:
            return
        frames = as_sequence(frames, np.float64, "stream", self.d)
        spring_push(self.flat, self.offsets, self.column, self.starts, frames, self.samples,
                    self.end_cost, self.end_start, self.history)
        self.samples += len(frames)

    def best_matches(self, window: int, recent: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each template's best match lying in the last ``window`` samples, ending in the last ``recent``.

        ``recent`` None: anywhere in the window.  Returns ``(score, start, end)``,
        each (n_templates,): cost per template frame (inf: no match) and the
        match's first and last sample numbers of the stream (inclusive).
        """
        window = min(int(window), self.history, self.samples)
        n = len(self.labels)
        if window <= 0:
            return np.full(n, np.inf), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        first = self.samples - window
        slots = np.arange(first, self.samples) % self.history
        costs = self.end_cost[:, slots] / self.lengths[:, None]
        costs[self.end_start[:, slots] < first] = np.inf  # the match must lie within the window
        if recent is not None:
            costs[:, :max(0, window - int(recent))] = np.inf
        best = np.argmin(costs, axis=1)
        rows = np.arange(n)
        return costs[rows, best], self.end_start[rows, slots[best]], first + best

    def ranking(self, window: int, recent: int | None = None) -> list[Recognition]:
        """Classes by their best match in the last ``window`` samples (starting inside it).

        ``recent``: only matches ending in the last ``recent`` samples count
        (what is being performed now, not a while ago).
        """
        return self.rank_classes(*self.best_matches(window, recent))

    def rank_classes(self, scores, starts, ends) -> list[Recognition]:
        """Classes by their best template of :meth:`best_matches`' result (ties: the first template)."""
        best = {}
        for k in np.argsort(scores, kind="stable"):
            score = float(scores[k])
            if not np.isfinite(score):
                break
            if self.labels[k] not in best:
                best[self.labels[k]] = Recognition(self.labels[k], score, int(k), int(starts[k]), int(ends[k]))
        return sorted(best.values(), key=lambda r: (r.score, r.label))
