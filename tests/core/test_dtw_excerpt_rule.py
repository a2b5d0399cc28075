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

RULES = [ExcerptRule(t, c) for t, c in itertools.product((2, 3), ("accumulated", "normalized"))]


def every_path(n, m, runs):
    """Every allowed path as a list of ``(i, j, entered_diagonally)``, by depth-first search."""
    out = []

    def extend(path):
        i, j, _ = path[-1]
        if i == n - 1:
            out.append(list(path))
        for h in range(runs + 1):  # a diagonal step, then h horizontal ones
            cells = [(i + 1, j + 1, True)] + [(i + 1, j + 1 + t, False) for t in range(1, h + 1)]
            if i + 1 < n and cells[-1][1] < m:
                extend(path + cells)
        for v in range(1, runs + 1):  # a diagonal step, then v vertical ones
            cells = [(i + 1, j + 1, True)] + [(i + 1 + t, j + 1, False) for t in range(1, v + 1)]
            if cells[-1][0] < n and j + 1 < m:
                extend(path + cells)

    for s in range(m):
        for v in range(runs + 1):  # the first cell counts as entered diagonally: a vertical run may follow
            cells = [(0, s, True)] + [(t, s, False) for t in range(1, v + 1)]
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
        weight = [2.0 if diagonal and rule.weighted else 1.0 for _, _, diagonal in path]
        total = sum(w * c[i, j] for w, (i, j, _) in zip(weight, path))
        if rule.weighted:
            assert sum(weight) == n + path[-1][1] - path[0][1] + 1  # weights sum to n + L, whatever the path
        best[path[-1][1]] = min(best[path[-1][1]], total)
    cost, choice = reference.slope_accumulated(c, rule.runs, rule.weighted)
    assert np.array_equal(np.isfinite(cost[-1]), np.isfinite(best))
    finite = np.isfinite(best)
    assert np.allclose(cost[-1][finite], best[finite], rtol=1e-12)
    allowed = {tuple((i, j) for i, j, _ in p) for p in every_path(n, m, rule.runs)}
    for end in np.flatnonzero(finite):  # the backtracked path is allowed and has the cost
        path = reference.slope_backtrack(choice, end, rule.runs)
        steps = np.diff(path, axis=0)
        diagonal = np.concatenate([[True], (steps == 1).all(axis=1)])
        weights = np.where(diagonal & rule.weighted, 2.0, 1.0)
        assert np.isclose((weights * c[path[:, 0], path[:, 1]]).sum(), cost[-1, end], rtol=1e-12)
        assert tuple(map(tuple, path)) in allowed
        lo, hi = rule.frames(n)
        assert lo <= end - path[0, 1] + 1 <= hi


def test_the_frames_a_rule_allows_are_reached():
    for rule in (CLASSIC, ExcerptRule()):
        for n in (1, 2, 3, 5, 7):
            lengths = {p[-1][1] - p[0][1] + 1 for p in every_path(n, 3 * n, rule.runs) if p[0][1] == 0}
            assert (min(lengths), max(lengths)) == rule.frames(n)


def test_the_normalized_cost_divides_by_query_and_excerpt_frames():
    rng = np.random.default_rng(1)
    q, y = rng.normal(size=(9, 3)), rng.normal(size=(50, 3))
    weighted, starts = reference.slope_subsequence(q, y, 2, True)
    normalized, same = reference.slope_normalized(q, y, 2)
    assert np.array_equal(starts, same)
    ends = np.flatnonzero(np.isfinite(weighted))
    assert np.array_equal(normalized[ends], weighted[ends] / (9 + ends - starts[ends] + 1))


def test_rules_refuse_what_they_do_not_know():
    with pytest.raises(ValueError, match="tempo"):
        ExcerptRule(tempo=4)
    with pytest.raises(ValueError, match="cost"):
        ExcerptRule(cost="mean")
