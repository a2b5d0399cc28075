"""The window's validated protocol: chosen on the database actors only, tested on the query actors."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from app.state.retrieval.evaluation import evaluate_actors
from app.state.retrieval.protocols import validate_library

CLASSES = ("squat", "kick", "wave")
WIDTH = {"a": 15, "ghat": 10}


def _collections(actors=("bd", "bk", "tr"), seed=0, scramble=None):
    """Two feature sets; each class a distinct smooth pattern, each document a noisy copy of it."""
    rng = np.random.default_rng(seed)
    records, sequences = [], {fs: [] for fs in WIDTH}
    t = np.linspace(0, 1, 40)[:, None]
    for c, label in enumerate(CLASSES):
        for actor in actors:
            for take in range(2):
                records.append(SimpleNamespace(id=len(records), label=label, actor=actor, name=f"{actor}{label}{take}",
                                               path=f"/x/{actor}_{label}_{take}"))
                for fs, d in WIDTH.items():
                    base = np.sin(2 * np.pi * (c + 1) * t + np.arange(d)) * (1 + c)
                    values = base + rng.normal(0, 0.3, (40, d))
                    if scramble is not None and actor == scramble:
                        values = rng.normal(0, 3.0, (40, d))  # the query actor's data replaced by noise
                    sequences[fs].append(np.asarray(values, dtype=np.float32))
    return {fs: SimpleNamespace(records=records, sequences=sequences[fs], rate=30.0) for fs in WIDTH}


def test_the_choice_does_not_see_the_query_actor():
    first = validate_library(_collections(), {"tr"})
    other = validate_library(_collections(scramble="tr"), {"tr"})
    assert first.note == "" and set(first.settings) == {"a", "ghat"}
    assert first.settings == other.settings and first.scores == other.scores
    assert first.test["ghat"].max_f.tolist() != other.test["ghat"].max_f.tolist()  # the test does see it
    assert first.equal["a"].size == 4  # two database actors x two takes per class


def test_one_database_actor_is_said_not_validated():
    result = validate_library(_collections(actors=("bd", "tr")), {"tr"})
    assert not result.settings and "two or more database actors" in result.note and "bd" in result.note


def test_evaluate_actors_gives_the_papers_protocol_the_validated_one_and_equal_sizes():
    result = evaluate_actors(_collections(), ["tr"])
    paper = result.evaluations["ghat"]
    assert paper.class_sizes.tolist() == [4, 4, 4] and paper.chance == pytest.approx([paper.chance[0]] * 3)
    assert set(result.validated.test) == {"a", "ghat"} and result.equal["a"].documents == 12
    skipped = evaluate_actors(_collections(), ["tr"], validated=False)
    assert skipped.validated.note == "not asked" and not skipped.validated.test
