"""From a motion file to the feature sequences a library stores (also used for queries)."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from app.core.features import FEATURE_SETS
from app.core.inertial import InertialRecording
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.features import LIBRARY_RATE, retrieval_features
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of

_CHUNK = 1 << 20


@dataclass(frozen=True, eq=False)
class ExtractedFeatures:
    """Feature sequences of one recording at the library rate.

    Attributes
    ----------
    sequences : dict of str to (T, d) float32
        Per feature set that could be computed.
    skipped : dict of str to str
        Feature set -> why it is missing (e.g. v_ĝ without orientations).
    format : str
        Source format (``"amc"``, ``"c3d"``, ``"mtmanager"``...).
    source_rate : float
    source_frames : int
    gap_fraction : float
        Share of source frames that were interpolated (largest over the sets).
    """

    sequences: dict
    skipped: dict = field(default_factory=dict)
    format: str = ""
    source_rate: float = 0.0
    source_frames: int = 0
    gap_fraction: float = 0.0


def content_hash(path: str | Path, extra: tuple = ()) -> str:
    """SHA-256 of a file, or of every file of a folder (names and bytes, sorted), plus ``extra`` files.

    An AMC's hash includes its ASF (``extra``): a changed skeleton changes the motion.
    """
    path = Path(path)
    digest = hashlib.sha256()
    files = sorted(p for p in path.iterdir() if p.is_file()) if path.is_dir() else [path]
    for item in list(files) + [Path(e) for e in extra]:
        digest.update(item.name.encode("utf-8") + b"\0")
        with open(item, "rb") as handle:
            while chunk := handle.read(_CHUNK):
                digest.update(chunk)
    return digest.hexdigest()


def hash_of_motion(path: str | Path) -> str:
    """:func:`content_hash` of a motion file, with its skeleton for AMC files when one is found."""
    path = Path(path)
    extra: tuple = ()
    if path.suffix.lower() == ".amc":
        from app.io.acclaim.amc import find_skeleton
        try:
            extra = (find_skeleton(path),)
        except MotionFileError:
            extra = ()  # loading will report the missing skeleton
    try:
        return content_hash(path, extra)
    except OSError as exc:
        raise MotionFileError(path, f"cannot be read: {exc.strerror or exc}") from None


def recording_features(recording: InertialRecording, feature_sets=tuple(FEATURE_SETS),
                       rate: float = LIBRARY_RATE, source: str = "", sensors=None) -> ExtractedFeatures:
    """Feature sequences of ``recording`` for every set that it supports.

    ``sensors`` (body places, in column order) restricts the features to a
    subset of the paper's five, for a query with fewer units.

    Raises
    ------
    MotionFileError
        No feature set can be computed (the message gives each reason).
    """
    sequences, skipped, gaps = {}, {}, 0.0
    for fs in feature_sets:
        try:
            values, gap = retrieval_features(recording, fs, rate, tuple(sensors) if sensors else PAPER_SENSORS)
        except (KeyError, ValueError) as exc:
            skipped[fs] = str(exc.args[0]) if exc.args else str(exc)
            continue
        if len(values) < 2:
            skipped[fs] = f"shorter than two frames at {rate:g} Hz"
            continue
        sequences[fs], gaps = values, max(gaps, gap)
    if not sequences:
        reasons = "; ".join(f"{fs}: {why}" for fs, why in skipped.items())
        raise MotionFileError(source or recording.provenance.source, f"no feature set can be computed ({reasons})")
    return ExtractedFeatures(sequences, skipped, str(recording.provenance.format), float(recording.rate),
                             int(recording.n_frames), gaps)


def file_features(path: str | Path, feature_sets=tuple(FEATURE_SETS), rate: float = LIBRARY_RATE, *,
                  mapping: dict | None = None, placements=None, skeleton=None, sensors=None,
                  level: bool = False) -> ExtractedFeatures:
    """Load any motion file (or Xsens trial folder) and compute its library features.

    Mocap goes through its virtual sensors (``placements``, default the built-in
    HDM05 ones); an Xsens trial needs ``mapping`` to name its body places.
    ``sensors`` restricts the features to those body places; ``level`` turns
    every unit into the library's sensor frame from its mean gravity direction
    (:func:`app.core.retrieval.calibration.level_to_library`, for real units
    strapped on in any orientation).

    Raises
    ------
    MotionFileError
        The file is missing, unreadable, or gives no features.
    """
    motion = load_motion(path, skeleton=skeleton, mapping=mapping)
    recording = sensors_of(motion, placements)
    if np.isnan(recording.rate) or recording.n_frames < 2:
        raise MotionFileError(path, "holds fewer than two frames")
    if level:
        from app.core.retrieval.calibration import level_to_library
        recording = level_to_library(recording)[0]
    extracted = recording_features(recording, feature_sets, rate, str(path), sensors)
    return replace(extracted, format=str(motion.provenance.format))  # the file's format, not "virtual"
