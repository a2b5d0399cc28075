"""The paper's measures of a whole distance matrix (Sect. 4.2, Fig. 4): one :class:`Evaluation` per feature set.

:func:`evaluate` computes them from a full query x document distance matrix
(the maximum F-measure needs the whole ranking, K = number of documents).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.retrieval import measures as ev
from app.core.retrieval.chance import class_chance


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The paper's measures for one feature set (Fig. 4).

    Attributes
    ----------
    classes : (C,) str
        Row/column labels: the query classes, then library-only classes.
    confusion : (C, C) float
        Class distribution among the ``top`` best-ranked documents per query class.
    true_matches : (n_queries,) int
        True matches among each query's ``top`` best-ranked documents.
    true_match_distribution : (top + 1,) int
        Queries with exactly t true matches, t = 0..top.
    max_f : (n_queries,) float
        Maximum F-measure over the whole ranking, per query.
    class_max_f : (C_q,) float
        ``max_f`` averaged over the queries of each query class (``query_classes_present``).
    query_classes_present : (C_q,) str
    mean_max_f : float
        Average of ``class_max_f`` over the classes (the last column of Fig. 4 c).
    top : int
    class_sizes : (C_q,) int
        T, the documents of each query class in the ranked library.
    chance : (C_q,) float
        The expected maximum F-measure of a random ranking with that T of all N documents
        (:func:`app.core.retrieval.chance.chance_max_f`); ``mean_chance`` its average over the classes.
    """

    classes: np.ndarray
    confusion: np.ndarray
    true_matches: np.ndarray
    true_match_distribution: np.ndarray
    max_f: np.ndarray
    class_max_f: np.ndarray
    query_classes_present: np.ndarray
    mean_max_f: float
    top: int
    class_sizes: np.ndarray
    chance: np.ndarray
    mean_chance: float


def class_order(query_classes, document_classes) -> np.ndarray:
    """Classes that have queries (sorted), then those only in the library (sorted)."""
    queried = sorted(set(np.asarray(query_classes).tolist()))
    rest = sorted(set(np.asarray(document_classes).tolist()) - set(queried))
    return np.array(queried + rest)


def evaluate(distances, query_classes, document_classes, top: int = 10) -> Evaluation:
    """Confusion, true matches and maximum F-measure from a distance matrix.

    Parameters
    ----------
    distances : (n_queries, n_documents) float
    query_classes : (n_queries,) labels
    document_classes : (n_documents,) labels
    top : int
        How many best-ranked documents the confusion matrix and the true-match
        counts look at (the paper: 10).
    """
    distances = np.asarray(distances, dtype=float)
    query_classes, document_classes = np.asarray(query_classes), np.asarray(document_classes)
    if distances.shape != (len(query_classes), len(document_classes)):
        raise ValueError(f"distances must be ({len(query_classes)}, {len(document_classes)}), "
                         f"got {distances.shape}")
    ranking = ev.ranking_from_distances(distances)
    classes = class_order(query_classes, document_classes)
    _, confusion = ev.confusion_matrix(query_classes, ranking, document_classes, top=top, classes=classes)
    counts = ev.true_match_counts(query_classes, ranking, document_classes, top=top)
    max_f = ev.max_f_measure(query_classes, ranking, document_classes)
    present = np.array(sorted(set(query_classes.tolist())))
    _, class_f, mean_f = ev.mean_per_class(query_classes, max_f, present)
    sizes = np.array([int((document_classes == c).sum()) for c in present], dtype=np.int64)
    chance = class_chance(present, document_classes)
    return Evaluation(classes, confusion, counts, ev.true_match_distribution(counts, top=top), max_f, class_f,
                      present, mean_f, top, sizes, chance, float(np.nanmean(chance)) if len(chance) else float("nan"))
