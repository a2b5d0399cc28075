"""The work behind the retrieval panel, without Qt: libraries, queries, rankings, alignments.

Every function taking ``state`` runs in a :class:`~app.ui.workers.tasks.TaskRunner`
worker and passes ``state.progress`` / ``state.should_stop`` on to the io
layer.  Rankings go through :func:`app.core.retrieval.ranking.rank` on the library's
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

from app.core.dtw import warping_path
from app.core.features.extraction import NoFeatureSetError, recording_features
from app.core.features.sets import FEATURE_SETS
from app.core.inertial import InertialRecording
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.calibration import level_to_library
from app.core.retrieval.ranking import Ranking, rank
from app.core.retrieval.settings import sensor_columns
from app.io.errors import MotionFileError
from app.io.library import IndexReport, MotionLibrary, index_folder
from app.io.loader import load_motion, sensors_of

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


def open_library(state, folder) -> OpenLibrary:
    """Read a library folder and prepare every feature set (worker)."""
    library = MotionLibrary(folder)
    collections = {}
    for number, fs in enumerate(FEATURE_SETS, start=1):
        collection = library.features(fs)
        if len(collection):
            # Pack the documents once and warm the search kernels up here, not on the first query:
            # a cold numba kernel compiles (or loads its cache) holding the GIL for up to seconds.
            rank(collection.sequences[0], collection.dtw_library, k=len(collection))
            collections[fs] = collection
        state.progress(number, len(FEATURE_SETS), f"prepared {fs}")
    return OpenLibrary(library, collections)


def build_library(state, root, out) -> OpenLibrary:
    """Index the folder ``root`` into the library ``out`` (re-indexes only what changed), then open it.

    A stop request keeps what was indexed so far (the index's own behaviour).
    """
    report = index_folder(root, out, progress=state.progress, should_stop=state.should_stop)
    opened = open_library(state, out)
    opened.report = report
    return opened


@dataclass(frozen=True)
class Query:
    """A query: the sensors of a motion (or of a time range of it) and their feature sequences.

    Attributes
    ----------
    name : str
    recording : InertialRecording
        Real or virtual sensors, at their own rate.
    start_frame : int
        First frame of ``recording`` in the motion it was cut from.
    sequences : dict of str to (T, d) float32
        At the library rate, per feature set it supports; the columns of ``sensors`` only.
    skipped : dict of str to str
        Feature set -> why it is missing.
    sensors : tuple of str
        The body places compared, in the library's column order: all five, or the subset the
        recording has (e.g. hip and shanks of a lower-body setup).
    levelled : dict of str to float
        Unit -> degrees it was turned to the library's sensor frame from its mean gravity
        (:func:`~app.core.retrieval.calibration.level_to_library`); empty when not levelled.
    """

    name: str
    recording: InertialRecording
    start_frame: int
    sequences: dict
    skipped: dict
    sensors: tuple = tuple(PAPER_SENSORS)
    levelled: dict = field(default_factory=dict)

    @property
    def all_sensors(self) -> bool:
        return tuple(self.sensors) == tuple(PAPER_SENSORS)

    def describe(self) -> str:
        """Which sensors the query compares, for the status line (empty with all five, not levelled)."""
        parts = [] if self.all_sensors else [f"sensors {', '.join(self.sensors)} only"]
        if self.levelled:
            parts.append("real units levelled by their mean gravity")
        return "; ".join(parts)


def present_sensors(recording: InertialRecording) -> tuple:
    """The paper's body places that ``recording`` has, in the library's column order."""
    names = set(recording.names)
    return tuple(s for s in PAPER_SENSORS if s in names)


def make_query(recording: InertialRecording, name: str, rate: float, frames: tuple[int, int] | None = None,
               level: bool = False) -> Query:
    """The :class:`Query` of ``recording`` (optionally only ``frames`` = (start, stop)).

    A recording with only some of the five body places (real setups often lack the forearm
    units) compares those places only: :func:`rank_query` restricts the library's columns to
    them.  ``level`` turns every unit into the library's sensor frame by its mean gravity, for
    real units strapped on in any orientation (pitch right, roll as far as the axes happen to lie).

    Raises
    ------
    MotionFileError
        The recording (or range) gives no feature set (too short, or none of the five places).
    """
    start = 0
    if frames is not None:
        start, stop = max(0, int(frames[0])), min(recording.n_frames, int(frames[1]))
        if stop - start < 2:
            raise MotionFileError(name, "the selected time range is shorter than two frames")
        recording = recording[start:stop]
    sensors = present_sensors(recording)
    if not sensors:
        raise MotionFileError(name, f"has none of the body places {', '.join(PAPER_SENSORS)} (its sensors: "
                                    f"{', '.join(recording.names)[:120]}); name them with a device mapping")
    levelled = {}
    if level:
        recording, levelled = level_to_library(recording)
    try:
        extracted = recording_features(recording, rate=rate, source=name, sensors=sensors)
    except NoFeatureSetError as exc:
        raise MotionFileError(name, exc.problem) from None
    return Query(name, recording, start, dict(extracted.sequences), dict(extracted.skipped), sensors, levelled)


def query_from_path(state, path, rate: float) -> Query:
    """Load any motion file or recording folder and make it a query (worker)."""
    recording = sensors_of(load_motion(path))
    return make_query(recording, str(path), rate)


def query_of_document(state, document, frames, rate: float) -> Query:
    """The open document's sensors (or ``frames`` of them) as the query (worker)."""
    return make_query(document.sensors, str(document.path), rate, frames)


def query_of_units(state, recording: InertialRecording, name: str, rate: float, level: bool) -> Query:
    """Real units (an overlay's recording) as the query, named by the take they were recorded with (worker)."""
    return make_query(recording, name, rate, level=level)


def document_columns(query: Query, feature_set: str, sequence: np.ndarray) -> np.ndarray:
    """A library document's ``sequence`` with the columns ``query`` compares (all of them for all five)."""
    if query.all_sensors:
        return sequence
    return np.ascontiguousarray(sequence[:, sensor_columns(feature_set, query.sensors)])


def query_sequence(query: Query, feature_set: str) -> np.ndarray:
    """The query's (T, d) features of ``feature_set``, or a one-line error naming the query."""
    if feature_set not in query.sequences:
        why = query.skipped.get(feature_set, "not computed")
        raise MotionFileError(query.name, f"has no {feature_set} features ({why}); choose another feature set")
    return query.sequences[feature_set]


def rank_query(state, query: Query, collection) -> Ranking:
    """Every document of ``collection`` ranked for ``query`` (nearest first), on the query's sensors."""
    fs = collection.feature_set
    sequence = query_sequence(query, fs)
    if query.all_sensors:
        documents = collection.dtw_library
    else:
        documents = [document_columns(query, fs, doc) for doc in collection.sequences]
    return rank(sequence, documents, k=len(collection))


def made_query(state, query: Query | None, make: tuple) -> Query:
    """``query``, or when it is not cached the query ``make`` = (function, *args) makes (worker)."""
    if query is not None:
        return query
    fn, *args = make
    return fn(state, *args)


def search_worker(state, query: Query | None, make: tuple, collection) -> tuple[Query, Ranking]:
    """Worker: make the query unless it is cached (:func:`made_query`), then rank ``collection``."""
    query = made_query(state, query, make)
    return query, rank_query(state, query, collection)


def classes_among(records, indices) -> str:
    """``"classes among the 10 best: hop 7, jog 3"``: how often each class comes back, most first."""
    counts: dict[str, int] = {}
    for index in indices:
        label = records[index].label or "unlabelled"
        counts[label] = counts.get(label, 0) + 1
    tally = ", ".join(f"{label} {n}" for label, n in sorted(counts.items(), key=lambda item: (-item[1], item[0])))
    return f"classes among the {len(indices)} best: {tally}"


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
