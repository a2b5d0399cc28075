"""The tempo range and the costs of excerpt search: the plain reference against every path, on tiny inputs.

:func:`app.core.dtw.pair.reference.slope_accumulated` is the definition the kernels are
tested against bit for bit; here it is checked against an independent enumeration of
every warping path the rule allows (:mod:`app.core.dtw.excerpt.rule`): a start cell in
the first row, an optional vertical run from it, then composite steps, each a diagonal
step followed by up to ``runs`` horizontal or vertical ones.
"""

import itertools

import numpy as np
import pytest

from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.pair import reference

RULES = [ExcerptRule(t, c) for t, c in itertools.product((2, 3), ("accumulated", "normalized", "per-frame"))]
WEIGHTS = {"accumulated": {"d": 1.0, "h": 1.0, "v": 1.0}, "normalized": {"d": 2.0, "h": 1.0, "v": 1.0},
           "per-frame": {"d": 1.0, "h": 0.0, "v": 1.0}}


def every_path(n, m, runs):
    """Every allowed path as a list of ``(i, j, how the cell is entered: "d", "h" or "v")``, depth first."""
    out = []

    def extend(path):
        i, j, _ = path[-1]
        if i == n - 1:
            out.append(list(path))
        for h in range(runs + 1):  # a diagonal step, then h horizontal ones
            cells = [(i + 1, j + 1, "d")] + [(i + 1, j + 1 + t, "h") for t in range(1, h + 1)]
            if i + 1 < n and cells[-1][1] < m:
                extend(path + cells)
        for v in range(1, runs + 1):  # a diagonal step, then v vertical ones
            cells = [(i + 1, j + 1, "d")] + [(i + 1 + t, j + 1, "v") for t in range(1, v + 1)]
            if cells[-1][0] < n and j + 1 < m:
                extend(path + cells)

    for s in range(m):
        for v in range(runs + 1):  # the first cell counts as entered diagonally: a vertical run may follow
            cells = [(0, s, "d")] + [(t, s, "v") for t in range(1, v + 1)]
            if cells[-1][0] < n:
                extend(cells)
    return out


@pytest.mark.parametrize("rule", RULES, ids=lambda r: r.describe())
@pytest.mark.parametrize("seed", range(6))
def test_the_reference_is_the_best_allowed_path(rule, seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 5)), int(rng.integers(1, 9))
    q, y = rng.normal(size=(n, 2)), rng.normal(size=(m, 2))
    c = reference.cost_matrix(q, y)
    best = np.full(m, np.inf)
    for path in every_path(n, m, rule.runs):
        weight = [WEIGHTS[rule.cost][how] for _, _, how in path]
        total = sum(w * c[i, j] for w, (i, j, _) in zip(weight, path))
        if rule.weighted:
            assert sum(weight) == n + path[-1][1] - path[0][1] + 1  # weights sum to n + L, whatever the path
        if rule.free_horizontal:
            assert sum(weight) == n  # one cell per query frame, whatever the path
        best[path[-1][1]] = min(best[path[-1][1]], total)
    cost, choice = reference.slope_accumulated(c, rule.runs, rule.weighted, rule.free_horizontal)
    assert np.array_equal(np.isfinite(cost[-1]), np.isfinite(best))
    finite = np.isfinite(best)
    assert np.allclose(cost[-1][finite], best[finite], rtol=1e-12)
    allowed = {tuple((i, j) for i, j, _ in p) for p in every_path(n, m, rule.runs)}
    for end in np.flatnonzero(finite):  # the backtracked path is allowed and has the cost
        path = reference.slope_backtrack(choice, end, rule.runs)
        steps = np.diff(path, axis=0)
        how = np.concatenate([["d"], np.where((steps == 1).all(axis=1), "d", np.where(steps[:, 0] == 1, "v", "h"))])
        weights = np.array([WEIGHTS[rule.cost][x] for x in how])
        assert np.isclose((weights * c[path[:, 0], path[:, 1]]).sum(), cost[-1, end], rtol=1e-12)
        assert tuple(map(tuple, path)) in allowed
        lo, hi = rule.frames(n)
        assert lo <= end - path[0, 1] + 1 <= hi


def test_the_frames_a_rule_allows_are_reached():
    for rule in (CLASSIC, ExcerptRule()):
        for n in (1, 2, 3, 5, 7):
            lengths = {p[-1][1] - p[0][1] + 1 for p in every_path(n, 3 * n, rule.runs) if p[0][1] == 0}
            assert (min(lengths), max(lengths)) == rule.frames(n)


def test_the_normalized_costs_divide_by_their_weights():
    rng = np.random.default_rng(1)
    q, y = rng.normal(size=(9, 3)), rng.normal(size=(50, 3))
    weighted, starts = reference.slope_subsequence(q, y, 2, True)
    normalized, same = reference.slope_normalized(q, y, 2)
    assert np.array_equal(starts, same)
    ends = np.flatnonzero(np.isfinite(weighted))
    assert np.array_equal(normalized[ends], weighted[ends] / (9 + ends - starts[ends] + 1))
    free, starts = reference.slope_subsequence(q, y, 2, False, True)
    per_frame, same = reference.slope_per_frame(q, y, 2)
    assert np.array_equal(starts, same) and np.array_equal(per_frame, free / 9)


def test_a_match_at_any_length_costs_the_same_per_query_frame():
    # a constant pose held for 28 frames against a 10-frame query of it: accumulated, the 28-frame match costs
    # 2.8 times the 10-frame one (each horizontal step pays); per query frame both cost the same
    from app.core.dtw import excerpt_warping_path
    q, held = np.ones((10, 2)), np.full((28, 2), 1.1)  # 28 frames: the longest match of 10 at 3x
    cell = np.sqrt(2) * 0.1
    for cost, short, long in (("accumulated", 10 * cell, 28 * cell), ("per-frame", cell, cell),
                              ("normalized", cell, cell)):
        rule = ExcerptRule(3, cost)
        assert np.isclose(excerpt_warping_path(q, held[:10], rule)[1], short)
        assert np.isclose(excerpt_warping_path(q, held, rule)[1], long)


def test_rules_refuse_what_they_do_not_know():
    with pytest.raises(ValueError, match="tempo"):
        ExcerptRule(tempo=4)
    with pytest.raises(ValueError, match="cost"):
        ExcerptRule(cost="mean")
