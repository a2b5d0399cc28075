"""The chance level of the maximum F-measure (exact) against a simulation, and equal class sizes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from app.core.retrieval.balanced import equal_size_scores
from app.core.retrieval.chance import chance_max_f, equal_class_subsets, simulated_max_f
from app.core.retrieval.evaluation import evaluate


def _enumerated(t: int, n: int) -> float:
    """The mean over every placement of the T relevant documents among N ranks."""
    values = []
    for positions in itertools.combinations(range(n), t):
        hits = np.cumsum(np.isin(np.arange(n), positions))
        values.append(np.max(2 * hits / (np.arange(1, n + 1) + t)))
    return float(np.mean(values))


@pytest.mark.parametrize("t, n", [(1, 1), (1, 2), (2, 5), (3, 9), (4, 10)])
def test_chance_equals_the_enumeration_of_every_ranking(t, n):
    assert chance_max_f(t, n) == pytest.approx(_enumerated(t, n), abs=1e-12)


@pytest.mark.parametrize("t, n", [(9, 188), (36, 188), (10, 100)])
def test_chance_agrees_with_a_seeded_simulation(t, n):
    mean, error = simulated_max_f(t, n, draws=100_000, seed=1)
    assert error < 5e-4
    assert chance_max_f(t, n) == pytest.approx(mean, abs=4 * error)
    # above the F of the whole ranking (precision T/N, recall 1), the bound a quick estimate gives
    assert chance_max_f(t, n) > 2 * t / (n + t)


def test_chance_is_bad_input_free():
    with pytest.raises(ValueError, match="1 <= relevant <= documents"):
        chance_max_f(0, 5)
    with pytest.raises(ValueError):
        chance_max_f(6, 5)


def test_evaluation_carries_class_sizes_and_chance():
    document_classes = np.array(["a"] * 6 + ["b"] * 2)
    distances = np.random.default_rng(0).random((3, 8))
    result = evaluate(distances, ["a", "b", "b"], document_classes)
    assert result.class_sizes.tolist() == [6, 2]
    assert result.chance == pytest.approx([chance_max_f(6, 8), chance_max_f(2, 8)])
    assert result.mean_chance == pytest.approx(np.mean(result.chance))


def test_random_distances_score_the_chance_level_on_average():
    rng = np.random.default_rng(3)
    document_classes = np.array(["a"] * 20 + ["b"] * 5)
    queries = ["a"] * 2000 + ["b"] * 2000
    result = evaluate(rng.random((4000, 25)), queries, document_classes)
    assert result.class_max_f == pytest.approx(result.chance, abs=0.01)


def test_equal_class_subsets_are_seeded_and_equal_sized():
    labels = np.array(["a"] * 7 + ["b"] * 3 + ["c"] * 5)
    subsets, size = equal_class_subsets(labels, draws=4, seed=2)
    assert size == 3 and len(subsets) == 4
    for keep in subsets:
        assert sorted(labels[keep].tolist()) == ["a"] * 3 + ["b"] * 3 + ["c"] * 3
    again, _ = equal_class_subsets(labels, draws=4, seed=2)
    assert all(np.array_equal(x, y) for x, y in zip(subsets, again))
    assert not all(np.array_equal(x, subsets[0]) for x in subsets[1:])  # the draws differ


def test_equal_size_scores_average_the_subsets_evaluations():
    rng = np.random.default_rng(5)
    labels = np.array(["a"] * 8 + ["b"] * 3)
    distances = rng.random((4, 11))
    queries = ["a", "a", "b", "b"]
    result = equal_size_scores(distances, queries, labels, draws=3, seed=0)
    subsets, _ = equal_class_subsets(labels, 3, 0)
    expected = np.mean([evaluate(distances[:, k], queries, labels[k]).mean_max_f for k in subsets])
    assert result.mean_max_f == pytest.approx(expected)
    assert result.size == 3 and result.documents == 6 and result.chance == pytest.approx(chance_max_f(3, 6))


def test_a_large_library_uses_the_threshold_grid_within_its_bound(monkeypatch):
    import app.core.retrieval.chance as chance

    exact = chance.chance_max_f(36, 188)
    monkeypatch.setattr(chance, "MAX_THRESHOLDS", 512)
    chance.chance_max_f.cache_clear()
    try:
        gridded = chance.chance_max_f(36, 188)
    finally:
        chance.chance_max_f.cache_clear()
    assert exact - 1 / 512 <= gridded <= exact
