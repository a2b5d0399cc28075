"""Index a folder of motion files into a library; re-indexing redoes only what changed.

What counts as a document (found recursively, in sorted order):

* every ``.c3d`` and ``.amc`` file (AMC: the ASF is found by name, see
  :func:`app.io.acclaim.amc.find_skeleton`), and every ``.mvnx`` file;
* every folder holding Xsens MT Manager or DOT exports: one trial, all its
  sensors together (``mapping`` names device ids by body place).

A file whose content hash (with its ASF, for AMC) equals the catalog's is not
read again; a changed one is re-read; files that vanished from the folder are
dropped.  A file that cannot be read is reported (``progress`` and the report)
and skipped; it is tried again on the next run.  ``should_stop()`` is checked
between files: what was done so far is kept.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable


from app.core.features.library_rate import LIBRARY_RATE
from app.core.features.sets import FEATURE_SETS
from app.io.errors import MotionFileError
from app.io.write_faults import fault_message
from app.io.xsens.detect import detect_xsens_format

from .catalog import Catalog, CatalogDamaged, DocumentRecord
from .isolation import probe_native_reader
from .lock import library_writer
from .extract import file_features, hash_of_motion
from .labels import parse_labels
from .repair import repair_if_damaged, set_aside
from .store import open_feature_file, remove_other_generations, write_generation

Progress = Callable[[int, int, str], None]


@dataclass
class IndexReport:
    """What an index run did; paths as stored in the catalog (absolute)."""

    added: list = field(default_factory=list)
    updated: list = field(default_factory=list)
    unchanged: list = field(default_factory=list)
    removed: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)  # path -> problem
    stopped: bool = False
    rate: float = LIBRARY_RATE
    repaired: str = ""  # what was wrong with a damaged library this run rebuilt

    def summary(self) -> str:
        text = (f"{len(self.added)} added, {len(self.updated)} updated, {len(self.unchanged)} unchanged, "
                f"{len(self.removed)} removed, {len(self.failed)} failed")
        text += " (stopped early; the rest is not indexed)" if self.stopped else ""
        return text + (f"; the damaged library was rebuilt ({self.repaired[:120]})" if self.repaired else "")


def discover(root: str | Path) -> list[Path]:
    """The documents under ``root``: motion files and Xsens trial folders, sorted."""
    root = Path(root)
    if root.is_file():
        return [root]
    found, trials = [], set()
    for path in sorted(root.rglob("*")):
        if not path.is_file() or any(part.startswith(".") for part in path.relative_to(root).parts):
            continue
        suffix = path.suffix.lower()
        if suffix in (".c3d", ".amc", ".mvnx"):
            found.append(path)
        elif suffix in (".txt", ".csv") and path.parent not in trials \
                and detect_xsens_format(path) in ("mtmanager", "xsens_dot"):
            trials.add(path.parent)
            found.append(path.parent)
    return sorted(found)


class _PreviousStore:
    """Lazy access to the current generation's rows (each file is mapped once)."""

    def __init__(self, folder: Path, generation: int, segments: dict):
        self.folder, self.generation, self.segments = folder, generation, segments
        self._open: dict = {}

    def _array(self, fs: str):
        if fs not in self._open:
            self._open[fs] = open_feature_file(self.folder, fs, self.generation)
        return self._open[fs]

    def readers(self, record: DocumentRecord) -> dict:
        """Feature set -> callable returning the document's (T, d) rows."""
        def reader(fs, start, stop):
            return lambda: self._array(fs)[start:stop]
        return {fs: reader(fs, *self.segments[fs][record.id]) for fs in self.segments
                if record.id in self.segments[fs]}


def index_folder(root: str | Path, library: str | Path, *, rate: float | None = None,
                 feature_sets=tuple(FEATURE_SETS), mapping: dict | None = None, placements=None,
                 progress: Progress | None = None, should_stop: Callable[[], bool] | None = None,
                 select: Callable[[Path], bool] | None = None) -> IndexReport:
    """Index ``root`` into the library folder ``library`` (created if needed).

    Parameters
    ----------
    root : path
        Folder of motion files (or one file).
    library : path
        Library folder: ``catalog.sqlite`` and ``features/``.
    rate : float, optional
        Common feature rate in Hz; default the library's, or 30 Hz for a new one
        (see :mod:`app.core.features.library_rate`).
    feature_sets : sequence of str
    mapping : dict, optional
        Xsens device id -> body place, for Xsens trials.
    placements : PlacementSet, optional
        Virtual-sensor placements for mocap (default: built-in HDM05).
    progress : callable, optional
        ``progress(done, total, message)`` after each document (message names
        the file and what happened, e.g. ``"failed: ...: problem"``).
    should_stop : callable, optional
        ``should_stop() -> bool``, checked before each document.
    select : callable, optional
        ``select(path) -> bool``: index only the documents it accepts (the others
        count as absent from ``root``).

    Raises
    ------
    MotionFileError
        ``root`` does not exist, or ``rate`` contradicts the library's.
    """
    root, library = Path(root), Path(library)
    if not root.exists():
        raise MotionFileError(root, "no such folder or file to index")
    with library_writer(library):
        repaired, stores = repair_if_damaged(library)
        try:
            report = _index_locked(root, library, rate, feature_sets, mapping, placements, progress,
                                   should_stop, select, stores)
        except (sqlite3.DatabaseError, CatalogDamaged, UnicodeDecodeError) as exc:
            # damage that reading did not show (SQLite meets some bad pages only when writing):
            # set the catalog aside and index from scratch, once -- unless the disk is full or read-only
            if fault_message(exc) is not None:
                raise
            repaired = str(exc)
            set_aside(library)
            report = _index_locked(root, library, rate, feature_sets, mapping, placements, progress,
                                   should_stop, select, [])
        report.repaired = repaired
    return report


def _index_locked(root: Path, library: Path, rate, feature_sets, mapping, placements, progress, should_stop,
                  select, checked_stores) -> IndexReport:
    report = IndexReport()
    with Catalog(library) as catalog:
        if rate is not None and catalog.rate is not None and float(rate) != catalog.rate:
            raise MotionFileError(library, f"the library stores features at {catalog.rate:g} Hz, not {rate:g} Hz; "
                                           "index into a new library to change the rate")
        rate = float(rate or catalog.rate or LIBRARY_RATE)
        report.rate = rate
        generation = catalog.generation
        old = {d.path: d for d in catalog.documents()}
        old_segments = {fs: catalog.segments(fs) for fs in FEATURE_SETS}
        previous_store = _PreviousStore(library, generation, old_segments)
        candidates = [p for p in discover(root) if select is None or select(p)]
        found = {str(p.resolve()) for p in candidates}
        scope = str(root.resolve())
        kept, kept_sequences, failures = [], [], {}
        done_paths = set()
        for number, path in enumerate(candidates, start=1):
            if should_stop is not None and should_stop():
                report.stopped = True
                break
            key = str(path.resolve())
            done_paths.add(key)
            digest = ""
            try:
                digest = hash_of_motion(path)
                previous = old.get(key)
                if previous is not None and previous.content_hash == digest:
                    kept.append(previous)
                    kept_sequences.append(previous_store.readers(previous))
                    report.unchanged.append(key)
                    message = f"unchanged: {path}"
                else:
                    probe_native_reader(path)  # a file that crashes ezc3d fails alone, the run goes on
                    extracted = file_features(path, feature_sets, rate, mapping=mapping, placements=placements)
                    labels = parse_labels(path, root if root.is_dir() else None)
                    frames = len(next(iter(extracted.sequences.values())))
                    kept.append(DocumentRecord(key, digest, labels.label, labels.actor, extracted.format,
                                               extracted.source_rate, extracted.source_frames, frames,
                                               extracted.gap_fraction))
                    kept_sequences.append(extracted.sequences)
                    (report.updated if previous is not None else report.added).append(key)
                    message = f"{'updated' if previous is not None else 'indexed'}: {path}"
                    if extracted.skipped:
                        skipped = ", ".join(f"{fs}: {why}" for fs, why in extracted.skipped.items())
                        message += f" (without {skipped})"
            except Exception as exc:  # noqa: BLE001 -- one broken file must never end the run
                problem = exc.problem if isinstance(exc, MotionFileError) else \
                    MotionFileError(path, f"{type(exc).__name__}: {exc}").problem  # one short line
                failures[key] = (digest, problem)
                report.failed[key] = problem
                message = f"failed: {path}: {problem}"
            if progress is not None:
                progress(number, len(candidates), message)
        for path, record in old.items():
            inside = path == scope or path.startswith(scope.rstrip("/") + "/")
            if inside and path not in found:
                report.removed.append(path)
            elif path not in done_paths and path not in report.removed:
                # outside this root, or not reached before a stop: keep as it is
                kept.append(record)
                kept_sequences.append(previous_store.readers(record))
        if report.added or report.updated or report.removed or catalog.rate is None or \
                len(kept) != len(old):
            generation += 1
            segments, stores = write_generation(library, generation, FEATURE_SETS, kept_sequences)
        else:
            segments = [{fs: old_segments[fs][r.id] for fs in FEATURE_SETS if r.id in old_segments[fs]}
                        for r in kept]
            stores = checked_stores  # hashed by repair_if_damaged; recorded with this commit
        forget = [p for p in done_paths if p not in failures] + report.removed
        catalog.commit_generation(rate, generation, [replace(r, id=None) for r in kept], segments, failures, forget,
                                  stores)
        remove_other_generations(library, generation)
    return report
