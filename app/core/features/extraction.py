"""Every feature set a recording supports, as a library stores them (documents and queries alike).

:func:`recording_features` runs :func:`~app.core.features.pipeline.retrieval_features`
for each requested set and keeps, instead of failing, the reason a set cannot
be computed (v_ĝ of units without orientations, a missing body place, a clip
shorter than two library frames).  Pure computation: reading a file and
hashing it is the io layer's part (:mod:`app.io.library.extract`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from app.core.features.library_rate import LIBRARY_RATE
from app.core.features.pipeline import retrieval_features
from app.core.features.sets import FEATURE_SETS
from app.core.inertial import InertialRecording
from app.core.placements import PAPER_SENSORS


class NoFeatureSetError(ValueError):
    """Not one of the requested feature sets can be computed for a recording.

    Parameters
    ----------
    source : str
        The recording's name (a path, usually), for the message.
    problem : str
        Why, per feature set.
    """

    def __init__(self, source: str, problem: str):
        super().__init__(f"{source}: {problem}")
        self.source, self.problem = source, problem


@dataclass(frozen=True, eq=False)
class ExtractedFeatures:
    """Feature sequences of one recording at the library rate.

    Attributes
    ----------
    sequences : dict of str to (T, d) float32
        Per feature set that could be computed (m/s² or radians).
    skipped : dict of str to str
        Feature set -> why it is missing (e.g. v_ĝ without orientations).
    format : str
        Source format (``"amc"``, ``"c3d"``, ``"mtmanager"``...).
    source_rate : float
        Hz.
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


def recording_features(recording: InertialRecording, feature_sets=tuple(FEATURE_SETS),
                       rate: float = LIBRARY_RATE, source: str = "", sensors=None) -> ExtractedFeatures:
    """Feature sequences of ``recording`` for every set that it supports.

    Parameters
    ----------
    recording : InertialRecording
        Real or virtual sensors named by body place.
    feature_sets : sequence of {"a", "ahat", "ghat"}
    rate : float
        The library's rate, Hz.
    source : str
        Name for messages (default: the recording's provenance).
    sensors : sequence of str or None
        Body places, in column order, restricting the features to a subset of
        the paper's five (a query with fewer units); None for all five.

    Raises
    ------
    NoFeatureSetError
        No feature set can be computed (the message gives each reason).
    """
    sequences, skipped, gaps = {}, {}, 0.0
    order = tuple(sensors) if sensors else PAPER_SENSORS
    for fs in feature_sets:
        try:
            values, gap = retrieval_features(recording, fs, rate, order)
        except (KeyError, ValueError) as exc:
            skipped[fs] = str(exc.args[0]) if exc.args else str(exc)
            continue
        if len(values) < 2:
            skipped[fs] = f"shorter than two frames at {rate:g} Hz"
            continue
        sequences[fs], gaps = values, max(gaps, gap)
    if not sequences:
        reasons = "; ".join(f"{fs}: {why}" for fs, why in skipped.items())
        raise NoFeatureSetError(source or str(recording.provenance.source),
                                f"no feature set can be computed ({reasons})")
    return ExtractedFeatures(sequences, skipped, str(recording.provenance.format), float(recording.rate),
                             int(recording.n_frames), gaps)
