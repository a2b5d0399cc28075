"""A query, and the one way to build it from a description of where it comes from.

The window's query source rows and ``xmodal query`` both describe the query as a
:class:`QueryDescription` (a file, the open document or a time range of it, the
real units drawn over it, the last live recording; the body places compared;
the feature sets; levelling) and hand it to :func:`build_query`, so the same
description gives the same :class:`Query`, feature bits included.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.core.features.extraction import NoFeatureSetError, recording_features
from app.core.features.sets import FEATURE_SETS
from app.core.inertial import InertialRecording
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.calibration import level_to_library
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of
from app.state.retrieval.sensors import compared_sensors, is_all

KINDS = ("file", "document", "units")  # read from a path / an open document's sensors / a recording in memory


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
        The body places compared, in the library's column order
        (:func:`~app.state.retrieval.sensors.compared_sensors`).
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
        return is_all(self.sensors)

    def describe(self) -> str:
        """Which sensors the query compares, for the status line (empty with all five, not levelled)."""
        parts = [] if self.all_sensors else [f"sensors {', '.join(self.sensors)} only"]
        if self.levelled:
            parts.append("real units levelled by their mean gravity")
        return "; ".join(parts)


def make_query(recording: InertialRecording, name: str, rate: float, frames: tuple[int, int] | None = None,
               level: bool = False, sensors=None, feature_sets=tuple(FEATURE_SETS)) -> Query:
    """The :class:`Query` of ``recording`` (optionally only ``frames`` = (start, stop)).

    ``sensors`` (None: every one of the five places the recording has) are the places compared
    (:func:`~app.state.retrieval.sensors.compared_sensors`).  ``level`` turns every unit into the
    library's sensor frame by its mean gravity, for real units strapped on in any orientation.

    Raises
    ------
    MotionFileError
        The recording (or range) gives no feature set (too short, or none of the places).
    """
    start = 0
    if frames is not None:
        start, stop = max(0, int(frames[0])), min(recording.n_frames, int(frames[1]))
        if stop - start < 2:
            raise MotionFileError(name, "the selected time range is shorter than two frames")
        recording = recording[start:stop]
    compared = compared_sensors(recording.names, sensors, name)
    levelled = {}
    if level:
        recording, levelled = level_to_library(recording)
    try:
        extracted = recording_features(recording, tuple(feature_sets), rate=rate, source=name, sensors=compared)
    except NoFeatureSetError as exc:
        raise MotionFileError(name, exc.problem) from None
    return Query(name, recording, start, dict(extracted.sequences), dict(extracted.skipped), compared, levelled)


def query_sequence(query: Query, feature_set: str) -> np.ndarray:
    """The query's (T, d) features of ``feature_set``, or a one-line error naming the query."""
    if feature_set not in query.sequences:
        why = query.skipped.get(feature_set, "not computed")
        raise MotionFileError(query.name, f"has no {feature_set} features ({why}); choose another feature set")
    return query.sequences[feature_set]


@dataclass(frozen=True)
class QueryDescription:
    """Where a query comes from and what it compares: plain data the window and the command line build.

    Attributes
    ----------
    kind : str
        ``"file"`` (read ``name``: a motion file or a recording folder, e.g. the last live
        recording), ``"document"`` (the open document ``data``), ``"units"`` (the recording ``data``,
        e.g. real units drawn over the take ``name``).
    name : str
        The query's name: its file or folder (the take, for units).
    frames : (start, stop) or None
        Frames of the motion (stop exclusive): a time range; None: all of it.
    sensors : tuple of str or None
        Body places compared; None: every one of the five the recording has.
    feature_sets : tuple of str
        Feature sets computed (the window computes all, to re-rank without recomputing).
    level : bool
        Level every real unit by its mean gravity.
    mapping, placements : Path or None
        For a file: device-mapping TOML (Xsens ids to body places), virtual-sensor placement TOML.
    skeleton : str or None
        For an AMC file: its ASF.
    origin : str
        What to name in an error when it is not ``name`` (the units' folder).
    data : MotionDocument or InertialRecording or None
        The document or recording (not compared: a description names it by ``id`` in :attr:`key`).
    """

    kind: str
    name: str
    frames: tuple | None = None
    sensors: tuple | None = None
    feature_sets: tuple = tuple(FEATURE_SETS)
    level: bool = False
    mapping: Path | None = None
    placements: Path | None = None
    skeleton: str | None = None
    origin: str = ""
    data: object = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"query kind {self.kind!r} is not one of {KINDS}")
        if self.kind != "file" and self.data is None:
            raise ValueError(f"a {self.kind} query needs its data")

    @property
    def key(self) -> tuple:
        """Equal keys build equal queries (a cache key): the fields, and the data's identity."""
        return (self.kind, self.name, self.frames, self.sensors, self.feature_sets, self.level, self.mapping,
                self.placements, self.skeleton, None if self.data is None else id(self.data))

    @property
    def what(self) -> str:
        """The file or folder to name in an error."""
        return self.origin or self.name


def recording_of(description: QueryDescription) -> InertialRecording:
    """The inertial recording the description names (read from its file, or the document's sensors)."""
    if description.kind == "document":
        return description.data.sensors
    if description.kind == "units":
        return description.data
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping

    mapping = load_device_mapping(description.mapping) if description.mapping else None
    placements = read_placements(description.placements) if description.placements else None
    motion = load_motion(description.name, skeleton=description.skeleton, mapping=mapping)
    recording = sensors_of(motion, placements)
    if recording.rate != recording.rate or recording.n_frames < 2:  # NaN rate: no frames
        raise MotionFileError(description.name, "holds fewer than two frames")
    return recording


def build_query(description: QueryDescription, rate: float) -> Query:
    """The :class:`Query` of ``description`` with features at the library's ``rate`` (Hz).

    Raises
    ------
    MotionFileError
        The source cannot be read, lacks the sensors asked for, or gives no feature set.
    """
    return make_query(recording_of(description), description.name, rate, description.frames, description.level,
                      description.sensors, description.feature_sets)
