"""The cross-modal HDM05 benchmark (protocol in :mod:`app.core.retrieval.hdm05`): files in, queries out."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from app.core.features.extraction import NoFeatureSetError, recording_features
from app.core.features.library_rate import LIBRARY_RATE
from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.hdm05 import DATABASE_ACTORS, QUERY_ACTORS
from app.core.retrieval.simulation import QuerySimulation, simulate_mtx
from app.experiments.library_evaluation import QuerySet
from app.io.errors import MotionFileError
from app.io.library.indexer import IndexReport, index_folder
from app.io.library.labels import parse_labels
from app.io.library.library import MotionLibrary
from app.io.loader import load_motion, sensors_of


def cut_folder(data: str | Path) -> Path:
    """The folder of HDM05 cut AMC files in ``data`` (``data/cut_amc`` or ``data`` itself)."""
    data = Path(data)
    for candidate in (data / "cut_amc", data):
        if candidate.is_dir() and any(candidate.rglob("HDM_*_*_*_120.amc")):
            return candidate
    raise MotionFileError(data, "holds no HDM05 cut motions "
                                "(expected cut_amc/<class>/HDM_<actor>_<class>_<NNN>_120.amc)")


def _actor_of(path: Path) -> str:
    return parse_labels(path).actor


def benchmark_library_folder(data, cache: str | Path) -> Path:
    """The cached benchmark library for the data folder ``data``: one folder per data folder, keyed by
    its real path and its contents (name, size and modification time of every AMC and ASF file), so a
    second copy of the data, or changed data, never reuses another's documents."""
    root = Path(data).resolve()
    digest = hashlib.sha256(str(root).encode())
    for path in sorted(root.rglob("*")):
        if path.suffix.lower() in (".amc", ".asf") and path.is_file():
            info = path.stat()
            digest.update(f"\0{path.relative_to(root)}\0{info.st_size}\0{info.st_mtime_ns}".encode())
    return Path(cache) / f"hdm05-benchmark-library-{digest.hexdigest()[:16]}"


def build_database(data, library: str | Path, *, rate: float = LIBRARY_RATE, actors=DATABASE_ACTORS,
                   progress=None, should_stop=None) -> tuple[MotionLibrary, IndexReport]:
    """Index the cut motions of ``actors`` (virtual sensors from the skeleton) into ``library``.

    Raises
    ------
    MotionFileError
        ``library`` also holds documents from outside ``data`` (they would count as matches).
    """
    folder = cut_folder(data)
    report = index_folder(folder, library, rate=rate, progress=progress, should_stop=should_stop,
                          select=lambda p: _actor_of(p) in actors)
    database = MotionLibrary(library)
    this_run = set(report.added) | set(report.updated) | set(report.unchanged)  # found in ``folder`` now
    strangers = [d.path for d in database.documents if d.path not in this_run]
    if strangers:
        raise MotionFileError(library, f"holds {len(strangers)} documents from outside {folder} (e.g. "
                                       f"{Path(strangers[0]).name}); build the benchmark in a new library folder")
    return database, report


def simulated_queries(data, *, rate: float = LIBRARY_RATE, actors=QUERY_ACTORS, setup=QuerySimulation(),
                      seed: int = 0, feature_sets=tuple(FEATURE_SETS), limit_per_class: int | None = None,
                      progress=None, should_stop=None) -> QuerySet:
    """Cut motions of ``actors`` as simulated MTx recordings, features at ``rate``.

    Each query draws its mounting error and noise from ``SeedSequence([seed, n])``
    (n = its position in sorted order), so a run is reproducible.
    ``limit_per_class`` keeps only the first queries of each class (for quick tests).
    """
    files = sorted(p for p in cut_folder(data).rglob("HDM_*.amc") if _actor_of(p) in actors)
    if limit_per_class is not None:
        per_class: dict[str, int] = {}
        kept = []
        for path in files:
            label = parse_labels(path).label
            if per_class.get(label, 0) < limit_per_class:
                per_class[label] = per_class.get(label, 0) + 1
                kept.append(path)
        files = kept
    queries = QuerySet()
    for number, path in enumerate(files):
        if should_stop is not None and should_stop():
            break
        try:
            virtual = sensors_of(load_motion(path))
            recording, _ = simulate_mtx(virtual, np.random.default_rng(np.random.SeedSequence([seed, number])), setup)
            extracted = recording_features(recording, feature_sets, rate, str(path))
            labels = parse_labels(path)
            queries.add(str(path), labels.label, labels.actor, extracted.sequences)
            message = f"query: {path.name}"
        except (MotionFileError, NoFeatureSetError) as exc:
            queries.failed[str(path)] = exc.problem
            message = f"failed: {path}: {exc.problem}"
        if progress is not None:
            progress(number + 1, len(files), message)
    return queries
