"""From a motion file to the feature sequences a library stores (also used for queries): the reading.

This module does the I/O only -- load the file (:func:`app.io.loader.load_motion`)
and hash its bytes; the features themselves are
:func:`app.core.features.extraction.recording_features`.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import numpy as np

from app.core.features.extraction import ExtractedFeatures, NoFeatureSetError, recording_features
from app.core.features.library_rate import LIBRARY_RATE
from app.core.features.sets import FEATURE_SETS
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of

_CHUNK = 1 << 20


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
    try:
        extracted = recording_features(recording, feature_sets, rate, str(path), sensors)
    except NoFeatureSetError as exc:
        raise MotionFileError(path, exc.problem) from None
    return replace(extracted, format=str(motion.provenance.format))  # the file's format, not "virtual"
