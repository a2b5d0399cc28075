"""Excerpts of the HDM05 full takes at other tempos: is the true excerpt found first, with its true extent?

A 4 s excerpt of a full take's features (library rate, 30 Hz) is played at
``speed`` by resampling its feature sequence in time (:func:`time_stretch`:
linear interpolation onto ``round(frames / speed)`` frames, magnitudes
unchanged, so a pure change of tempo; a real faster performance would also
have larger accelerations).  It is searched among all the full takes'
documents; the answer counts as right when the first hit is in the excerpt's
take with start and end within :data:`TOLERANCE_S` of the excerpt's.
``benchmarks/bench_excerpt_tempo.py`` prints the table; the tests check the
default rule per tempo.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import ExcerptDocuments, find_excerpts

SPEEDS = (1 / 3, 0.5, 1.0, 2.0, 3.0)
TOLERANCE_S = 0.25
EXCERPT_S = 4.0
RATE = 30.0
#: The full takes (mocap, through the virtual sensors); the first two are long enough for excerpts.
TAKES = ("c3d/HDM_bd_05-01_01_120.c3d", "c3d/HDM_mm_01-02_03_120.c3d", "c3d/HDM_dg_06-03_03_120.c3d",
         "amc/HDM_dg_06-03_03_120.amc")


def time_stretch(sequence: np.ndarray, speed: float) -> np.ndarray:
    """``sequence`` (T, d) played ``speed`` times faster: (round(T / speed), d), linear interpolation in time."""
    frames = max(2, int(round(len(sequence) / speed)))
    t = np.linspace(0.0, len(sequence) - 1.0, frames)
    return np.stack([np.interp(t, np.arange(len(sequence)), sequence[:, k]) for k in range(sequence.shape[1])],
                    axis=1)


def take_features(hdm05: Path, feature_set: str) -> tuple[list[str], list[np.ndarray]]:
    """The full takes' features (T_i, d) at :data:`RATE` (names, sequences)."""
    from app.io.library.extract import file_features
    names, seqs = [], []
    for take in TAKES:
        path = hdm05 / take
        if path.exists():
            names.append(take)
            seqs.append(file_features(path, (feature_set,), RATE).sequences[feature_set].astype(np.float64))
    return names, seqs


def excerpt_starts(seqs, per_take: int = 3) -> list[tuple[int, int]]:
    """``(document, first frame)`` of the excerpts: ``per_take`` spread over each take long enough."""
    frames = int(EXCERPT_S * RATE)
    out = []
    for doc, seq in enumerate(seqs):
        if len(seq) >= frames + 2 * RATE:
            out.extend((doc, int(a)) for a in np.linspace(RATE, len(seq) - frames - RATE, per_take).round())
    return out


@dataclass(frozen=True)
class Outcome:
    """One excerpt at one speed under one rule: the first hit against the truth (frames at :data:`RATE`)."""

    speed: float
    document: int
    start: int
    end: int
    hit: object  # Excerpt or None

    @property
    def right(self) -> bool:
        tol = TOLERANCE_S * RATE
        return (self.hit is not None and self.hit.document == self.document
                and abs(self.hit.start - self.start) <= tol and abs(self.hit.end - self.end) <= tol)


def search_stretched(documents: ExcerptDocuments, seqs, doc: int, first: int, speed: float, rule: ExcerptRule,
                     k: int = 10):
    """The hits (k) of the excerpt at ``speed`` and its :class:`Outcome`."""
    frames = int(EXCERPT_S * RATE)
    query = time_stretch(seqs[doc][first:first + frames], speed)
    hits, _ = find_excerpts(query, documents, k, rule=rule)
    return hits, Outcome(speed, doc, first, first + frames - 1, hits[0] if hits else None)
