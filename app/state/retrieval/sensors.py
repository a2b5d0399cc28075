"""The sensor-subset rule, once: which body places a query compares, and those columns of the library.

A query compares the paper's five body places, or a subset of them: the places a
recording has (real setups often lack the forearm units), or the places asked
for (``--sensors`` on the command line).  The library's documents always hold
all five places' columns; a subset query is compared with the same places'
columns of every document, for a ranking, an excerpt search and a pair alike.
The command line and the window both go through these functions, so they
accept and refuse the same sensor subsets.
"""

from __future__ import annotations

import numpy as np

from app.core.placements import PAPER_SENSORS
from app.core.retrieval.settings import sensor_columns
from app.io.errors import MotionFileError


def compared_sensors(present, requested=None, source: str = "query") -> tuple:
    """The body places a query compares, in the library's column order.

    Parameters
    ----------
    present : iterable of str
        Sensor names of the query's recording.
    requested : iterable of str or None
        Body places asked for; None: every one of the five that the recording has.
    source : str
        Names the query in an error.

    Raises
    ------
    MotionFileError
        A requested place is not one of the five or not in the recording, or (none requested) the
        recording has none of the five.
    """
    names = set(present)
    if requested is None:
        sensors = tuple(s for s in PAPER_SENSORS if s in names)
        if not sensors:
            raise MotionFileError(source, f"has none of the body places {', '.join(PAPER_SENSORS)} (its sensors: "
                                          f"{', '.join(sorted(names))[:120]}); name them with a device mapping")
        return sensors
    requested = tuple(requested)
    unknown = [s for s in requested if s not in PAPER_SENSORS]
    if unknown:
        raise MotionFileError(source, f"sensors {', '.join(unknown)} are not body places of the library "
                                      f"({', '.join(PAPER_SENSORS)})")
    missing = [s for s in requested if s not in names]
    if missing:
        raise MotionFileError(source, f"has no sensor {', '.join(missing)} (its sensors: "
                                      f"{', '.join(sorted(names))[:120]})")
    if not requested:
        raise MotionFileError(source, "compares no sensor; name at least one body place")
    return tuple(s for s in PAPER_SENSORS if s in requested)


def is_all(sensors) -> bool:
    """Whether ``sensors`` are all five places (the library's documents are used as they are)."""
    return tuple(sensors) == tuple(PAPER_SENSORS)


def document_columns(sensors, feature_set: str, sequence: np.ndarray) -> np.ndarray:
    """A library document's (m, d) ``sequence`` with the columns of ``sensors`` (itself for all five)."""
    if is_all(sensors):
        return sequence
    return np.ascontiguousarray(sequence[:, sensor_columns(feature_set, sensors)])


def subset_documents(collection, sensors) -> list | None:
    """Every document of ``collection`` with the columns of ``sensors``: (m, d') float32 arrays; None for all five
    (the collection's own prepared documents are searched then)."""
    if is_all(sensors):
        return None
    return [document_columns(sensors, collection.feature_set, doc) for doc in collection.sequences]


def ranking_documents(collection, sensors):
    """What :func:`app.core.retrieval.ranking.rank` searches: the prepared library, or its columns of ``sensors``.

    Returns
    -------
    documents : DtwLibrary or list of (m, d') float32
        For the DTW search.
    arrays : list of (m, d') float32
        The same documents as plain arrays (pseudo-relevance feedback ranks them against each other).
    """
    subset = subset_documents(collection, sensors)
    if subset is None:
        return collection.dtw_library, collection.sequences
    return subset, subset
