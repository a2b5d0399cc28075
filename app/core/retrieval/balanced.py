"""The balanced variant: every class subsampled to the smallest class's size, averaged over draws.

With unequal class sizes a class's maximum F-measure has its own chance floor
(:mod:`app.core.retrieval.chance`), and the average over classes mixes them.
:func:`equal_size_evaluation` ranks the same queries against ``draws`` document
subsets in which every class keeps T_min documents (drawn with a fixed seed,
:func:`~app.core.retrieval.chance.equal_class_subsets`), so every class has
the same floor, and averages the per-class scores over the draws.

The distances are computed once, against the whole database (with its
standardisation and, for the feedback, its document x document matrix), and
each draw keeps its documents' columns: for the paper's protocol (raw units,
no feedback) that is exactly a run on the subset; with standardisation the
scale is the whole database's, not the subset's (a stated simplification:
it keeps the cost at one DTW run per setting).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.retrieval.chance import chance_max_f, equal_class_subsets
from app.core.retrieval.evaluation import evaluate
from app.core.retrieval.feedback import with_feedback
from app.core.retrieval.settings import RetrievalSettings


@dataclass(frozen=True)
class EqualSizeResult:
    """Per query class the maximum F-measure averaged over the draws.

    Attributes
    ----------
    classes : (C_q,) str
    class_max_f : (C_q,) float
        Mean over the draws of each class's averaged maximum F-measure.
    mean_max_f : float
        Mean over the draws of the average over classes.
    spread : float
        Standard deviation of that average over the draws.
    size, documents, draws : int
        T_min documents per class, C * T_min in all, the number of draws.
    chance : float
        The chance level of every class at this size (one value: all classes are equal).
    """

    classes: np.ndarray
    class_max_f: np.ndarray
    mean_max_f: float
    spread: float
    size: int
    documents: int
    draws: int
    chance: float


def equal_size_scores(distances, query_labels, document_labels, draws: int = 5, seed: int = 0,
                      document_distances=None, settings: RetrievalSettings | None = None) -> EqualSizeResult:
    """Evaluate a (Q, N) distance matrix on ``draws`` equal-size subsets of its documents.

    ``document_distances`` (N, N) and ``settings`` with ``feedback`` re-rank each subset with the
    feedback among the subset's own documents.
    """
    distances = np.asarray(distances, dtype=float)
    document_labels = np.asarray(document_labels)
    subsets, size = equal_class_subsets(document_labels, draws, seed)
    per_class, means = [], []
    for keep in subsets:
        matrix = distances[:, keep]
        if settings is not None and settings.feedback:
            matrix = with_feedback(matrix, np.asarray(document_distances)[np.ix_(keep, keep)], settings.feedback,
                                   settings.feedback_weight)
        result = evaluate(matrix, query_labels, document_labels[keep])
        per_class.append(result.class_max_f)
        means.append(result.mean_max_f)
        classes = result.query_classes_present
    n_classes = len(set(document_labels.tolist()))
    return EqualSizeResult(classes, np.mean(per_class, axis=0), float(np.mean(means)), float(np.std(means)),
                           size, size * n_classes, draws, chance_max_f(size, size * n_classes))
