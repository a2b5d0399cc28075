"""Evaluating a library against a set of labelled queries (the paper's Sect. 4.1-4.2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.balanced import equal_size_scores
from app.core.retrieval.evaluation import Evaluation, evaluate
from app.core.retrieval.hdm05 import abbreviations
from app.core.retrieval.ranking import all_distances
from app.io.atomic import write_text_atomic
from app.io.errors import MotionFileError
from app.io.evaluation.figure import write_figure
from app.io.evaluation.report import markdown, write_tables
from app.io.library.extract import file_features
from app.io.library.indexer import discover
from app.io.library.labels import parse_labels
from app.io.library.library import MotionLibrary, is_library
from app.state.retrieval.sensors import document_columns

#: ``distances(queries, documents, band=, normalization=) -> (Q, N) array``; :func:`all_distances` by default.
DistanceFunction = Callable[..., np.ndarray]


@dataclass
class QuerySet:
    """Labelled query sequences at the library rate, every feature set for every query."""

    names: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    actors: list = field(default_factory=list)
    sequences: dict = field(default_factory=dict)  # feature set -> list of (T, d) arrays
    failed: dict = field(default_factory=dict)  # name -> problem

    def add(self, name: str, label: str, actor: str, sequences: dict) -> None:
        self.names.append(name)
        self.labels.append(label)
        self.actors.append(actor)
        for fs, values in sequences.items():
            self.sequences.setdefault(fs, []).append(values)

    def __len__(self) -> int:
        return len(self.names)


def queries_from_paths(paths, rate: float, feature_sets=tuple(FEATURE_SETS), *, mapping=None, placements=None,
                       progress=None, should_stop=None, sensors=None, level: bool = False) -> QuerySet:
    """Queries from motion files, folders of them (labels as for indexing) or libraries.

    A query that cannot be read, or lacks one of ``feature_sets``, is recorded
    in ``failed`` and left out.  ``sensors`` and ``level`` as in
    :func:`app.io.library.extract.file_features` (a query library's columns are restricted to ``sensors``).
    """
    queries = QuerySet()
    items = []
    for path in map(Path, paths):
        if is_library(path):
            _add_library(queries, MotionLibrary(path), rate, feature_sets, sensors)
        elif path.is_dir() and not (discover(path) == [path]):
            items += [(p, path) for p in discover(path)]
        else:
            items.append((path, None))
    for number, (path, root) in enumerate(items, start=1):
        if should_stop is not None and should_stop():
            break
        try:
            extracted = file_features(path, feature_sets, rate, mapping=mapping, placements=placements,
                                      sensors=sensors, level=level)
            missing = [fs for fs in feature_sets if fs not in extracted.sequences]
            if missing:
                raise MotionFileError(path, "; ".join(f"no {fs}: {extracted.skipped[fs]}" for fs in missing))
            labels = parse_labels(path, root)
            queries.add(str(path), labels.label, labels.actor, extracted.sequences)
            message = f"query: {path}"
        except Exception as exc:  # noqa: BLE001 -- a broken query is reported, the others still count
            queries.failed[str(path)] = exc.problem if isinstance(exc, MotionFileError) else str(exc)
            message = f"failed: {path}: {queries.failed[str(path)]}"
        if progress is not None:
            progress(number, len(items), message)
    return queries


def _add_library(queries: QuerySet, library: MotionLibrary, rate: float, feature_sets, sensors=None) -> None:
    if library.rate != rate:
        raise MotionFileError(library.folder, f"query library is at {library.rate:g} Hz, the library at {rate:g} Hz")
    collections = {fs: library.features(fs) for fs in feature_sets}
    places = sensors or PAPER_SENSORS
    by_id = {fs: {r.id: document_columns(places, fs, s) for r, s in zip(c.records, c.sequences)}
             for fs, c in collections.items()}
    for record in library.documents:
        if all(record.id in by_id[fs] for fs in feature_sets):
            queries.add(record.path, record.label, record.actor, {fs: by_id[fs][record.id] for fs in feature_sets})
        else:
            queries.failed[record.path] = "lacks a feature set in its library"


def library_distances(library: MotionLibrary, queries: QuerySet, feature_sets=tuple(FEATURE_SETS), *,
                      band: int | None = None, normalization: str = "none",
                      distances: DistanceFunction = all_distances, sensors=None) -> dict:
    """Feature set -> ((Q, N) distances of ``queries`` to every document, (N,) document labels).

    ``sensors`` compares only those body places: the documents' columns are
    restricted to them, and the queries must hold exactly those (in that
    order, as :func:`queries_from_paths` with the same ``sensors`` makes them).
    """
    if not len(queries):
        raise MotionFileError(library.folder, "no query could be used" + "".join(
            f"; {name}: {why}" for name, why in list(queries.failed.items())[:5]))
    out = {}
    for fs in feature_sets:
        collection = library.features(fs)
        if not len(collection):
            raise MotionFileError(library.folder, f"holds no documents with the {fs} features")
        documents = collection.sequences
        if sensors:
            documents = [document_columns(sensors, fs, doc) for doc in documents]
        out[fs] = (distances(queries.sequences[fs], documents, band=band, normalization=normalization),
                   np.asarray(collection.labels))
    return out


def evaluate_library(library: MotionLibrary, queries: QuerySet, feature_sets=tuple(FEATURE_SETS), *,
                     band: int | None = None, normalization: str = "none", top: int = 10,
                     distances: DistanceFunction = all_distances, sensors=None) -> dict[str, Evaluation]:
    """Feature set -> :class:`Evaluation` of ``queries`` against every document of ``library``
    (arguments as :func:`library_distances`)."""
    matrices = library_distances(library, queries, feature_sets, band=band, normalization=normalization,
                                 distances=distances, sensors=sensors)
    return {fs: evaluate(m, queries.labels, labels, top=top) for fs, (m, labels) in matrices.items()}


@dataclass
class ProtocolComparison:
    """The settings given beside the paper's protocol, each also with equal class sizes.

    Attributes
    ----------
    given, paper : dict of str to Evaluation
        Per feature set; ``paper`` is ``given`` itself when the settings given are the paper's.
    equal_given, equal_paper : dict of str to EqualSizeResult
        Every class subsampled to the smallest class's size (:mod:`app.core.retrieval.balanced`).
    same : bool
        The settings given are the paper's protocol (plain DTW, accumulated cost, no band).
    """

    given: dict
    paper: dict
    equal_given: dict
    equal_paper: dict
    same: bool


def compare_protocols(library: MotionLibrary, queries: QuerySet, feature_sets=tuple(FEATURE_SETS), *,
                      band: int | None = None, normalization: str = "none", top: int = 10,
                      distances: DistanceFunction = all_distances, sensors=None, draws: int = 5,
                      seed: int = 0) -> ProtocolComparison:
    """:func:`evaluate_library` with the settings given and with the paper's (one more DTW run if they differ)."""
    same = band is None and normalization == "none"
    runs = {"given": library_distances(library, queries, feature_sets, band=band, normalization=normalization,
                                       distances=distances, sensors=sensors)}
    runs["paper"] = runs["given"] if same else library_distances(library, queries, feature_sets,
                                                                 distances=distances, sensors=sensors)
    ev = {k: {fs: evaluate(m, queries.labels, labels, top=top) for fs, (m, labels) in r.items()}
          for k, r in runs.items()}
    eq = {k: {fs: equal_size_scores(m, queries.labels, labels, draws, seed) for fs, (m, labels) in r.items()}
          for k, r in runs.items()}
    return ProtocolComparison(ev["given"], ev["paper"], eq["given"], eq["paper"], same)


def write_evaluation(out: str | Path, evaluations: dict[str, Evaluation], queries: QuerySet, setup: list[str],
                     paper=None, title: str = "", comparison: ProtocolComparison | None = None) -> list[Path]:
    """CSV tables, ``evaluation.md`` and ``fig4.png`` in ``out``; returns the files written.

    ``comparison`` adds the settings given beside the paper's protocol (and with equal class sizes).
    """
    out = Path(out)
    first = next(iter(evaluations.values()))
    codes = abbreviations([str(c) for c in first.classes])
    written = write_tables(out, evaluations, queries.names, queries.labels, paper)
    protocols = equal = None
    if comparison is not None:
        protocols = ({"paper's protocol = given": comparison.paper} if comparison.same
                     else {"given": comparison.given, "paper's protocol": comparison.paper})
        equal = ({"paper's protocol = given": comparison.equal_paper} if comparison.same
                 else {"given": comparison.equal_given, "paper's protocol": comparison.equal_paper})
    write_text_atomic(out / "evaluation.md", markdown(evaluations, setup, paper, codes, protocols, equal))
    written.append(out / "evaluation.md")
    written.append(write_figure(out / "fig4.png", evaluations, codes, title))
    return written
