"""The streaming matcher (SPRING) against the brute-force subsequence DTW, and the live ranking."""

import numpy as np
import pytest

from app.core.dtw.excerpt.scan import last_row
from app.core.dtw.excerpt.spring import StreamingMatcher


@pytest.mark.parametrize("seed", range(5))
def test_streamed_end_costs_equal_subsequence_dtw_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    d = int(rng.integers(1, 6))
    templates = [rng.normal(size=(int(n), d)).cumsum(0) for n in rng.integers(1, 20, 4)]
    stream = rng.normal(size=(150, d)).cumsum(0)
    matcher = StreamingMatcher(templates, ["a", "b", "a", "c"], history=150)
    cuts = np.sort(rng.integers(0, 150, 6))
    for part in np.split(stream, cuts):  # any chunking, empty chunks included
        matcher.push(part)
    for k, q in enumerate(templates):
        cost, starts = last_row(q, np.ascontiguousarray(stream.T))
        assert np.array_equal(matcher.end_cost[k], cost) and np.array_equal(matcher.end_start[k], starts)


def test_ranking_follows_the_performed_class():
    rng = np.random.default_rng(1)
    protos = {name: rng.normal(size=(30, 6)).cumsum(0) for name in ("jump", "squat", "wave")}
    matcher = StreamingMatcher(list(protos.values()), list(protos), history=90)
    for name in ("squat", "wave", "jump"):
        matcher.push(protos[name] + rng.normal(scale=0.05, size=(30, 6)))
        top = matcher.ranking(30)[0]  # the window of the last movement
        assert top.label == name and matcher.samples - 30 <= top.start <= top.end < matcher.samples
    assert sorted(r.label for r in matcher.ranking(90)) == ["jump", "squat", "wave"]  # each class once


def test_recent_keeps_only_matches_ending_in_the_newest_samples_and_equals_a_brute_force():
    rng = np.random.default_rng(4)
    templates = [rng.normal(size=(int(n), 3)).cumsum(0) for n in (5, 9, 14)]
    stream = rng.normal(size=(80, 3)).cumsum(0)
    matcher = StreamingMatcher(templates, ["a", "b", "a"], history=40)
    matcher.push(stream)
    scores, starts, ends = matcher.best_matches(30, recent=6)
    for k, q in enumerate(templates):
        cost, first = last_row(q, np.ascontiguousarray(stream.T))
        ok = [e for e in range(74, 80) if first[e] >= 50]  # ends in the last 6, starts in the last 30
        best = min(ok, key=lambda e: (cost[e], e)) if ok else None
        if best is None:
            assert scores[k] == np.inf
        else:
            assert scores[k] == cost[best] / len(q) and (starts[k], ends[k]) == (first[best], best)
    ranked = matcher.ranking(30, recent=6)
    assert [r.label for r in ranked] == sorted({"a", "b"}, key=lambda x: min(
        s for s, lab in zip(scores, ["a", "b", "a"]) if lab == x))
    assert all(74 <= r.end < 80 for r in ranked)
