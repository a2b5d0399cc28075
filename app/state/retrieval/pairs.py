"""A query and one of its hits, ready for paired playback (no Qt; built in a worker).

The DTW warping path is on the library rate (30 Hz by default); playback maps
each path cell ``(i, j)`` back to a frame of each document at its own rate, so
both bodies move in lockstep along the alignment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.state.document import MotionDocument, load_document
from app.state.retrieval.query import Query, query_sequence
from app.state.retrieval.search import Alignment, align
from app.state.retrieval.sensors import document_columns


@dataclass(frozen=True)
class PairData:
    """What the paired view plays.

    Attributes
    ----------
    query_document, match_document : MotionDocument
    query_start : int
        First frame of the query inside ``query_document`` (a time range query starts later).
    alignment : Alignment
    query_label, match_label : str
        Titles above the two views.
    match_start : int
        First frame of the aligned part of ``match_document`` (an excerpt of a long take starts later).
    """

    query_document: MotionDocument
    match_document: MotionDocument
    query_start: int
    alignment: Alignment
    query_label: str
    match_label: str
    match_start: int = 0

    @property
    def steps(self) -> int:
        return len(self.alignment.path)

    def frames_at(self, step: int) -> tuple[int, int]:
        """Frames of the query and the match document at path step ``step``."""
        i, j = self.alignment.path[int(np.clip(step, 0, self.steps - 1))]
        rate = self.alignment.rate
        qf = self.query_start + round(i * self.query_document.rate / rate)
        mf = self.match_start + round(j * self.match_document.rate / rate)
        return (int(min(qf, self.query_document.n_frames - 1)), int(min(mf, self.match_document.n_frames - 1)))

    def step_near(self, i: float, j: float) -> int:
        """The path step nearest to the cost-matrix cell ``(i, j)`` (query row, match column)."""
        path = self.alignment.path
        return int(np.argmin((path[:, 0] - i) ** 2 + (path[:, 1] - j) ** 2))


def open_pair(query: Query, query_document: MotionDocument | None, query_path: str | None,
              match_path: str) -> tuple[MotionDocument, MotionDocument, str]:
    """The query's document (read from ``query_path`` unless given), the match's, and the query's label."""
    if query_document is None:
        query_document = load_document(query_path)
    label = f"query: {query_document.path.name}" + (f" from frame {query.start_frame}" if query.start_frame else "")
    return query_document, load_document(match_path), label


def prepare_pair(query: Query, query_document: MotionDocument | None, query_path: str | None,
                 record, match_sequence: np.ndarray, feature_set: str, rate: float) -> PairData:
    """Load the match (and, if not shown yet, the query) document and align the two.

    Parameters
    ----------
    query : Query
    query_document : MotionDocument or None
        The query's document if already open; else it is read from ``query_path``.
    record : DocumentRecord
        The hit.
    match_sequence : (m, d) float32
        The hit's feature sequence in ``feature_set`` (all five sensors; the query's columns are taken).
    """
    query_document, match_document, query_label = open_pair(query, query_document, query_path, record.path)
    alignment = align(query_sequence(query, feature_set),
                      document_columns(query.sensors, feature_set, match_sequence), rate)
    match_label = f"match: {record.name} ({record.label}, {record.actor}), DTW {alignment.distance:.2f}"
    return PairData(query_document, match_document, query.start_frame, alignment, query_label, match_label)
