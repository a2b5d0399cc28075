"""Evaluating a set of queries against the open library, without Qt (a worker computes it).

The query set is the library's own documents of some actors (the HDM05
protocol: mm and tr query the bd/bk/dg database); the database is everything
else, so no query ever finds itself.  Distances come from
:func:`app.core.retrieval.ranking.all_distances`, the measures from
:func:`app.core.retrieval.evaluation.evaluate` (the paper's Fig. 4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.core.retrieval.balanced import equal_size_scores
from app.core.retrieval.evaluation import Evaluation, evaluate
from app.core.retrieval.hdm05 import abbreviations
from app.core.retrieval.ranking import all_distances
from app.io.errors import MotionFileError
from app.io.evaluation.figure import write_figure
from app.io.evaluation.report import write_tables
from app.state.retrieval.protocols import EQUAL_DRAWS, ValidatedProtocol, validate_library
from app.state.retrieval.search import Progress, ShouldStop, _never, _no_progress


@dataclass(frozen=True, eq=False)
class EvaluationResult:
    """Per feature set the evaluation, and what is needed to list and play a confusion cell.

    Attributes
    ----------
    evaluations : dict of str to Evaluation
    queries, database : dict of str to list of int
        Per feature set, indices into that set's collection records.
    rankings : dict of str to (Q, N) int
        Database positions (into ``database[fs]``) ranked per query, nearest first.
    collections : dict of str to FeatureCollection
    equal : dict of str to EqualSizeResult
        The paper's protocol with every class subsampled to the smallest class's size.
    validated : ValidatedProtocol
        The settings chosen on the database actors, tested on the query actors
        (:mod:`app.state.retrieval.protocols`).
    """

    evaluations: dict
    queries: dict
    database: dict
    rankings: dict
    collections: dict
    equal: dict = field(default_factory=dict)
    validated: ValidatedProtocol = field(default_factory=ValidatedProtocol)

    def cell(self, feature_set: str, row: int, column: int) -> list[tuple[int, int, int]]:
        """(query record, hit record, rank) of the queries of class ``row`` whose top hits are of class ``column``.

        Rows and columns index ``Evaluation.classes``; indices are into the collection's records.
        """
        result: Evaluation = self.evaluations[feature_set]
        records = self.collections[feature_set].records
        want_q, want_d = str(result.classes[row]), str(result.classes[column])
        pairs = []
        for qpos, q in enumerate(self.queries[feature_set]):
            if records[q].label != want_q:
                continue
            for rank, dpos in enumerate(self.rankings[feature_set][qpos][:result.top], start=1):
                d = self.database[feature_set][dpos]
                if records[d].label == want_d:
                    pairs.append((q, d, rank))
        return pairs


def evaluate_actors(collections: dict, query_actors, top: int = 10, progress: Progress = _no_progress,
                    should_stop: ShouldStop = _never, validated: bool = True) -> EvaluationResult:
    """Evaluate the documents of ``query_actors`` as queries against the others, per feature set.

    The paper's protocol (plain DTW on the raw features) per set, with equal class sizes too; with
    ``validated`` also the settings chosen on the database actors (:func:`validate_library`).
    ``progress(done, total, message)`` after each set; ``should_stop()`` true stops before the next.

    Raises
    ------
    MotionFileError
        No document of those actors, or none of the others, is in the library.
    """
    query_actors = {a.strip() for a in query_actors if a.strip()}
    evaluations, queries, database, rankings, equal = {}, {}, {}, {}, {}
    for number, (fs, collection) in enumerate(collections.items(), start=1):
        if should_stop():
            break
        records = collection.records
        q = [k for k, r in enumerate(records) if r.actor in query_actors]
        d = [k for k, r in enumerate(records) if r.actor not in query_actors]
        if not q or not d:
            raise MotionFileError(", ".join(sorted(query_actors)) or "(no actor)",
                                  f"needs documents of these actors and of others in the library "
                                  f"({len(q)} queries, {len(d)} database documents)")
        distances = all_distances([collection.sequences[k] for k in q], [collection.sequences[k] for k in d])
        evaluations[fs] = evaluate(distances, [records[k].label for k in q], [records[k].label for k in d], top)
        equal[fs] = equal_size_scores(distances, [records[k].label for k in q], [records[k].label for k in d],
                                      EQUAL_DRAWS)
        queries[fs], database[fs] = q, d
        rankings[fs] = np.argsort(distances, axis=1, kind="stable")
        progress(number, len(collections), f"evaluated {fs}: {len(q)} queries × {len(d)} documents")
    chosen = ValidatedProtocol(note="not asked")
    if validated and not should_stop():
        chosen = validate_library(collections, query_actors,
                                  lambda done, total, message: progress(done, total, f"validation: {message}"))
    return EvaluationResult(evaluations, queries, database, rankings, collections, equal, chosen)


def export(result: EvaluationResult, png_path, csv_folder) -> list:
    """The Fig. 4-like PNG and the CSV tables (confusion, true matches, per-query and per-class max F)."""
    first = next(iter(result.evaluations.values()))
    codes = abbreviations([str(c) for c in first.classes])
    written = [write_figure(png_path, result.evaluations, codes)] if png_path else []
    if csv_folder:
        fs = next(iter(result.evaluations))
        records = result.collections[fs].records
        names = [records[k].name for k in result.queries[fs]]
        labels = [records[k].label for k in result.queries[fs]]
        written += write_tables(csv_folder, result.evaluations, names, labels)
    return written
