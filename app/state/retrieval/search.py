"""The work behind the retrieval panel, without Qt: libraries, queries, rankings, alignments.

The long ones take ``progress(done, total, message)`` and ``should_stop()``
as plain callables (a worker's, in the window) and pass them on to the io
layer; the others take no worker at all.  Rankings go through :func:`app.core.retrieval.ranking.rank` on the library's
prepared :class:`~app.core.dtw.DtwLibrary` (``FeatureCollection.dtw_library``,
built once per feature set when the library is opened), so re-ranking for
another feature set costs one search (milliseconds on HDM05-sized libraries).
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.distance import cdist

from typing import Callable

from app.core.dtw import warping_path
from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.ranking import Ranking, rank
from app.io.errors import MotionFileError
from app.io.library import IndexReport, MotionLibrary, index_folder
from app.state.retrieval.query import Query, query_sequence
from app.state.retrieval.sensors import ranking_documents

Progress = Callable[[int, int, str], None]  # done, total, message
ShouldStop = Callable[[], bool]

FEATURE_LABELS = {"a": "v_a (accelerations)", "ahat": "v_â (pitch/roll of the acceleration)",
                  "ghat": "v_ĝ (pitch/roll of the orientation)"}


@dataclass
class OpenLibrary:
    """A library and its feature collections, prepared for DTW search.

    Attributes
    ----------
    library : MotionLibrary
    collections : dict of str to FeatureCollection
        Per feature set that has documents.
    report : IndexReport or None
        Of the build that made it (None when an existing library was opened).
    """

    library: MotionLibrary
    collections: dict = field(default_factory=dict)
    report: IndexReport | None = None

    @property
    def folder(self) -> Path:
        return self.library.folder

    @property
    def failures(self) -> dict:
        """Path -> problem of every file the index could not read."""
        failed = {path: problem for path, (_digest, problem) in self.library.failures.items()}
        if self.report is not None:
            failed.update(self.report.failed)
        return failed


def _no_progress(done: int, total: int, message: str = "") -> None:
    """A ``progress`` callable that reports nothing (a command, a test)."""


def _never() -> bool:
    return False


def open_library(folder, progress: Progress = _no_progress) -> OpenLibrary:
    """Read a library folder and prepare every feature set (``progress(done, total, message)`` per set)."""
    library = MotionLibrary(folder)
    collections = {}
    for number, fs in enumerate(FEATURE_SETS, start=1):
        # said before the set, not after: the first may take seconds (numba compiling the search kernels)
        progress(number - 1, len(FEATURE_SETS), f"preparing the {fs} features for search ({number}/{len(FEATURE_SETS)}) …")
        collection = library.features(fs)
        if len(collection):
            # Pack the documents once and warm the search kernels up here, not on the first query:
            # a cold numba kernel compiles (or loads its cache) holding the GIL for up to seconds.
            rank(collection.sequences[0], collection.dtw_library, k=len(collection))
            collections[fs] = collection
        progress(number, len(FEATURE_SETS), f"prepared {fs}")
    return OpenLibrary(library, collections)


def build_library(root, out, progress: Progress = _no_progress, should_stop: ShouldStop = _never) -> OpenLibrary:
    """Index the folder ``root`` into the library ``out`` (re-indexes only what changed), then open it.

    ``should_stop()`` true stops the index and keeps what was indexed so far (the index's own behaviour).
    """
    report = index_folder(root, out, progress=progress, should_stop=should_stop)
    opened = open_library(out, progress)
    opened.report = report
    return opened


def rank_query(query: Query, collection, k: int | None = None, *, band: int | None = None,
               normalization: str = "none", strategy: str = "auto", feedback: int = 0,
               feedback_weight: float = 1.0) -> Ranking:
    """The ``k`` (default: every) documents of ``collection`` nearest to ``query``, on the query's sensors.

    ``band``, ``normalization``, ``strategy`` as :func:`app.core.retrieval.ranking.rank`;
    ``feedback`` > 0 re-ranks by the query's ``feedback`` nearest documents' own distances
    (:func:`app.core.retrieval.feedback.rank_with_feedback`, weight ``feedback_weight``).

    Raises
    ------
    MotionFileError
        The query has no features of the collection's set, or the search refuses its parameters.
    """
    sequence = query_sequence(query, collection.feature_set)
    documents, arrays = ranking_documents(collection, query.sensors)
    k = len(collection) if k is None else k
    try:
        if feedback:
            from app.core.retrieval.feedback import rank_with_feedback
            return rank_with_feedback(sequence, documents, arrays, k, min(feedback, len(arrays)), feedback_weight,
                                      band=band, normalization=normalization)
        return rank(sequence, documents, k, band=band, normalization=normalization, strategy=strategy)
    except ValueError as exc:
        raise MotionFileError(query.name, str(exc)) from None


def class_tally(records, indices) -> str:
    """``"hop 7, jog 3"``: how often each class is among the documents ``indices``, most first (then by name)."""
    counts: dict[str, int] = {}
    for index in indices:
        label = records[index].label or "unlabelled"
        counts[label] = counts.get(label, 0) + 1
    return ", ".join(f"{label} {n}" for label, n in sorted(counts.items(), key=lambda item: (-item[1], item[0])))


def classes_among(records, indices) -> str:
    """``"classes among the 10 best: hop 7, jog 3"``, for the panel's status line."""
    return f"classes among the {len(indices)} best: {class_tally(records, indices)}"


@dataclass(frozen=True)
class Alignment:
    """Query and match aligned by DTW.

    Attributes
    ----------
    cost : (n, m) float
        Local cost ``||x_i - y_j||`` at the library rate.
    path : (L, 2) int
        Warping path from (0, 0) to (n-1, m-1).
    distance : float
        Accumulated cost along the path.
    rate : float
        Library rate, Hz (path indices are frames at this rate).
    """

    cost: np.ndarray
    path: np.ndarray
    distance: float
    rate: float


def align(query_sequence: np.ndarray, document_sequence: np.ndarray, rate: float, warp=warping_path) -> Alignment:
    """The :class:`Alignment` of two feature sequences (library rate).

    ``warp(q, d) -> (path, cost)`` gives the path: classical DTW, or
    :func:`app.core.dtw.excerpt_warping_path` for an excerpt of the excerpt search.
    """
    q = np.asarray(query_sequence, dtype=float)
    d = np.asarray(document_sequence, dtype=float)
    path, distance = warp(q, d)
    return Alignment(cdist(q, d), np.asarray(path), float(distance), float(rate))


def class_colour(label: str) -> tuple[int, int, int]:
    """A stable, light colour per class (table rows, heat-map labels)."""
    hue = (sum(ord(c) * 131 ** i for i, c in enumerate(label)) % 360) / 360.0
    r, g, b = colorsys.hls_to_rgb(hue, 0.82, 0.65)
    return round(r * 255), round(g * 255), round(b * 255)
