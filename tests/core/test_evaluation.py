"""Retrieval measures on hand-built rankings with answers worked out by hand."""

import numpy as np
import pytest

from app.core.retrieval.measures import (confusion_matrix, max_f_measure, mean_per_class, precision_recall_f,
                                 ranking_from_distances, true_match_counts, true_match_distribution)

# Library: six documents, classes A A A B B C.  Two queries: one A, one B.
DOCS = np.array(["A", "A", "A", "B", "B", "C"])
QUERIES = np.array(["A", "B"])
RANKING = np.array([
    [0, 3, 1, 5, 2, 4],  # A query: A B A C A B
    [5, 3, 0, 4, 1, 2],  # B query: C B A B A A
])


def test_ranking_from_distances_sorts_and_breaks_ties_by_index():
    dist = np.array([[3.0, 1.0, 1.0, 0.5]])
    assert ranking_from_distances(dist).tolist() == [[3, 1, 2, 0]]


def test_confusion_matrix_top_three():
    classes, frac = confusion_matrix(QUERIES, RANKING, DOCS, top=3)
    assert classes.tolist() == ["A", "B", "C"]
    np.testing.assert_allclose(frac, [[2 / 3, 1 / 3, 0], [1 / 3, 1 / 3, 1 / 3], [0, 0, 0]])


def test_confusion_matrix_averages_over_the_queries_of_a_class():
    ranking = np.array([[0, 1], [3, 0]])
    _, frac = confusion_matrix(["A", "A"], ranking, DOCS, top=2, classes=["A", "B"])
    np.testing.assert_allclose(frac, [[0.75, 0.25], [0, 0]])


def test_true_match_counts_and_distribution():
    counts = true_match_counts(QUERIES, RANKING, DOCS, top=4)
    assert counts.tolist() == [2, 2]  # A B A C and C B A B
    assert true_match_distribution(counts, top=4).tolist() == [0, 0, 2, 0, 0]
    assert true_match_counts(QUERIES, RANKING, DOCS, top=1).tolist() == [1, 0]


def test_precision_recall_f_per_rank():
    p, r, f = precision_recall_f(QUERIES, RANKING, DOCS)
    # A query: hits 1 1 2 2 3 3 of |T| = 3
    np.testing.assert_allclose(p[0], [1, 1 / 2, 2 / 3, 2 / 4, 3 / 5, 3 / 6])
    np.testing.assert_allclose(r[0], [1 / 3, 1 / 3, 2 / 3, 2 / 3, 1, 1])
    np.testing.assert_allclose(f[0, 2], 2 / 3)  # P = R = 2/3
    # B query: first hit at rank 2, so F_1 = 0 without a division by zero
    assert p[1, 0] == 0 and r[1, 0] == 0 and f[1, 0] == 0
    np.testing.assert_allclose(f[1, 1], 2 * 0.5 * 0.5 / 1.0)


def test_max_f_measure_and_class_means():
    best = max_f_measure(QUERIES, RANKING, DOCS)
    # A: F_5 = 2 * 0.6 * 1 / 1.6 = 0.75 is the best; B: F_4 = 2 * 0.5 * 1 / 1.5 = 2/3
    np.testing.assert_allclose(best, [0.75, 2 / 3])
    assert max_f_measure(QUERIES, RANKING, DOCS, max_rank=1).tolist() == [0.5, 0.0]
    classes, means, overall = mean_per_class(["A", "A", "B"], [1.0, 0.5, 0.2])
    assert classes.tolist() == ["A", "B"]
    np.testing.assert_allclose(means, [0.75, 0.2])
    assert overall == pytest.approx(0.475)


def test_perfect_ranking_has_f_one_everywhere_it_should():
    docs = np.repeat(np.arange(10), 10)  # the paper's 10 classes x 10 documents
    queries = np.arange(10)
    ranking = np.array([np.argsort(docs != c, kind="stable") for c in queries])
    assert np.all(max_f_measure(queries, ranking, docs) == 1.0)
    assert np.all(true_match_counts(queries, ranking, docs) == 10)
    _, frac = confusion_matrix(queries, ranking, docs)
    np.testing.assert_allclose(frac, np.eye(10))


def test_mismatched_ranking_shape_is_refused():
    with pytest.raises(ValueError, match="ranking must be"):
        precision_recall_f(QUERIES, RANKING[:1], DOCS)
