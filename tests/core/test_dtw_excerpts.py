"""Excerpt search: the pruned scan gives the brute force's excerpts, costs bit for bit.

Why the pruned result is exact: a cell is kept while its cost so far plus a
lower bound of what the rest of any path must pay stays within ``tau``, so
every cell of an optimal match with ``S[e] <= tau`` is kept with its exact
value; ``tau`` only falls, and only to upper bounds of the final k-th cost (the
k-th greedy cost of finished documents, or the k-th of candidates kept apart by
more than the longest match), so every end with ``S[e] <= tau_final`` is found;
and the greedy choice up to ``tau_final`` only looks at cheaper candidates.
These tests check it against the brute force and the plain reference
(:func:`app.core.dtw.pair.reference.slope_subsequence`) on random walks and real HDM05
features, and that shards merge to the same hits, under every rule
(:mod:`app.core.dtw.excerpt.rule`: tempo 1/2x-2x or 1/3x-3x, accumulated or
normalised cost; the normalised one is pruned on its weighted sum against tau
times the largest n + L, so the same argument holds).
"""

import numpy as np
import pytest

from app.core.dtw.excerpt.bound import block_boxes, query_boxes
from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.excerpt.scan import dense_scan, padded_transpose, pruned_scan, separated_kth
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts, merge_excerpts
from app.core.dtw.excerpt.tail import document_quarters
from app.core.dtw.pair import reference


RULES = [CLASSIC, ExcerptRule(), ExcerptRule(3, "normalized"), ExcerptRule(2, "normalized"),
         ExcerptRule(3, "accumulated"), ExcerptRule(2, "per-frame")]
rules = pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.tempo}x-{r.cost}")


def ref(q, y, rule):
    """The plain reference's cost and start of every end under ``rule``."""
    if rule.weighted:
        return reference.slope_normalized(q, y, rule.runs)
    if rule.free_horizontal:
        return reference.slope_per_frame(q, y, rule.runs)
    return reference.slope_subsequence(q, y, rule.runs)


def walks(rng, lengths, d):
    return [rng.normal(size=(int(m), d)).cumsum(0) for m in lengths]


def dense_row(q, y, rule=CLASSIC):
    """Cost and start of every end from the dense kernel (inf / -1 where no match ends)."""
    cand = np.empty((len(y) + 8, 4))
    count = dense_scan(np.ascontiguousarray(q, dtype=float), padded_transpose(y), len(y), 0, cand, 0, rule.runs,
                       rule.mode)
    cost, start = np.full(len(y), np.inf), np.full(len(y), -1)
    ends = cand[:count, 3].astype(int)
    cost[ends], start[ends] = cand[:count, 0], cand[:count, 2]
    return cost, start


@rules
@pytest.mark.parametrize("seed", range(25))
def test_dense_scan_equals_the_reference_bit_for_bit(seed, rule):
    rng = np.random.default_rng(seed)
    d = int(rng.choice([1, 3, 10, 15]))  # the unrolled kernels (10, 15) and the generic loop
    q = rng.normal(size=(int(rng.integers(1, 40)), d))
    y = rng.normal(size=(int(rng.integers(1, 130)), d))
    want_cost, want_start = ref(q, y, rule)
    cost, start = dense_row(q, y, rule)
    assert np.array_equal(cost, want_cost)  # inf where the reference has no match: same ends
    finite = np.isfinite(want_cost)
    assert np.array_equal(start[finite], want_start[finite])


def test_the_slope_limit_holds_along_reference_paths():
    rng = np.random.default_rng(3)
    q, y = rng.normal(size=(30, 4)), rng.normal(size=(120, 4))
    cost, choice = reference.slope_accumulated(reference.cost_matrix(q, y))
    c = reference.cost_matrix(q, y)
    for end in np.flatnonzero(np.isfinite(cost[-1])):
        path = reference.slope_backtrack(choice, end)
        steps = np.diff(path, axis=0)
        assert path[0, 0] == 0 and tuple(path[-1]) == (29, end)
        assert ((steps == [1, 1]) | (steps == [1, 0]) | (steps == [0, 1])).all(axis=1).all()
        off_diagonal = (steps != [1, 1]).any(axis=1)
        assert not (off_diagonal[1:] & off_diagonal[:-1]).any()  # never two off-diagonal steps in a row
        assert np.isclose(c[path[:, 0], path[:, 1]].sum(), cost[-1, end], rtol=1e-12)
        assert 15 <= end - path[0, 1] + 1 <= 60  # n / 2 .. 2 n document frames


def test_an_unconstrained_match_would_be_near_empty_the_slope_limited_one_is_not():
    # a still pose in the document matches every query frame cheaply in one frame without the limit
    rng = np.random.default_rng(5)
    q = rng.normal(scale=0.1, size=(40, 3))
    y = np.concatenate([rng.normal(size=(100, 3)), np.zeros((1, 3)), rng.normal(size=(100, 3))])
    classic_start, classic_end, _ = reference.subsequence_match(q, y)
    assert classic_end - classic_start + 1 <= 3
    for rule in (CLASSIC, ExcerptRule()):
        hit = brute_force_excerpts(q, [y], 1, rule)[0]
        assert hit.end - hit.start + 1 >= rule.frames(40)[0]  # 20 frames at 1/2x-2x, 14 at 1/3x-3x


@rules
@pytest.mark.parametrize("seed", range(30))
def test_pruned_equals_brute_force_on_random_walks(seed, rule):
    rng = np.random.default_rng(seed)
    d = int(rng.choice([1, 2, 5, 10, 15]))
    docs = walks(rng, rng.integers(1, 400, int(rng.integers(1, 6))), d)
    q = rng.normal(size=(int(rng.integers(1, 30)), d)).cumsum(0)
    k = int(rng.integers(1, 8))
    want = brute_force_excerpts(q, docs, k, rule)
    got, stats = find_excerpts(q, docs, k, rule=rule)
    assert got == want
    for hit in want:  # and the brute force is the plain reference's
        cost, starts = ref(q, docs[hit.document], rule)
        assert (cost[hit.end], starts[hit.end]) == (hit.cost, hit.start)
    assert stats.cells <= stats.cells_brute_force + 8 * len(q) * len(docs)


@rules
@pytest.mark.parametrize("seed", range(12))
def test_the_pruned_scan_finds_exactly_the_ends_within_tau(seed, rule):
    # the bound is a lower bound: for any tau, the ends found are those the reference puts at or below it
    rng = np.random.default_rng(50 + seed)
    d = int(rng.choice([2, 10, 15]))
    y = walks(rng, [int(rng.integers(100, 3000))], d)[0]
    q = y[40:40 + int(rng.integers(5, 60))] + rng.normal(scale=0.5, size=(1, d))
    want, want_start = ref(q, y, rule)
    tau = float(np.quantile(want[np.isfinite(want)], rng.uniform(0.001, 0.3)))
    ct = padded_transpose(y)
    lo, hi = block_boxes(ct, len(y))
    q_lo, q_hi = query_boxes(np.ascontiguousarray(q))
    cand, stats = np.empty((len(y) + 8, 4)), np.zeros(3, dtype=np.int64)
    count = pruned_scan(np.ascontiguousarray(q), ct, len(y), lo, hi, *document_quarters(ct, len(y)), q_lo, q_hi, 0,
                        10 ** 9, np.array([tau]),
                        1e-9, cand, 0, stats, rule.runs, rule.mode, rule.gap(len(q)))
    found = cand[:count]
    ends = np.flatnonzero(want <= tau)
    kept = found[found[:, 0] <= tau]
    assert np.array_equal(np.sort(kept[:, 3].astype(int)), ends)
    order = np.argsort(kept[:, 3])
    assert np.array_equal(kept[order, 0], want[ends]) and np.array_equal(kept[order, 2], want_start[ends])


@rules
@pytest.mark.parametrize("seed", range(8))
def test_tau_from_candidates_kept_apart_bounds_the_final_kth_cost(seed, rule):
    rng = np.random.default_rng(200 + seed)
    docs = walks(rng, rng.integers(200, 900, 3), 3)
    q = docs[0][50:80].copy()
    k = int(rng.integers(1, 6))
    final = brute_force_excerpts(q, docs, k, rule)[-1].cost
    docs_seen = docs[:1] + [docs[1][:int(rng.integers(100, 200))]]  # an unfinished document
    rows = []
    for index, doc in enumerate(docs_seen):
        cost, start = ref(q, doc, rule)
        ends = np.flatnonzero(np.isfinite(cost))
        rows.append(np.column_stack([cost[ends], np.full(len(ends), index), start[ends], ends]))
    cand = np.ascontiguousarray(np.concatenate(rows), dtype=float)
    apart = rule.frames(len(q))[1] + 2 * rule.gap(len(q)) + 2  # as pruned_scan keeps them apart
    assert separated_kth(cand, len(cand), k, apart) >= final


@rules
@pytest.mark.parametrize("seed", range(6))
def test_pruning_from_the_first_document_with_the_exact_kth_cost(seed, rule):
    # tau = the brute force's k-th cost from the start: every document is scanned under the tightest
    # threshold allowed, so the bounds prune as hard as they ever can, and the hits must still be identical
    rng = np.random.default_rng(100 + seed)
    d = int(rng.integers(2, 8))
    docs = walks(rng, rng.integers(200, 700, 4), d)
    q = docs[1][100:140] + rng.normal(scale=0.3, size=(40, d))
    k = int(rng.integers(2, 9))
    want = brute_force_excerpts(q, docs, k, rule)
    got, stats = find_excerpts(q, ExcerptDocuments(docs), k, tau=want[-1].cost, rule=rule)
    assert got == want
    assert stats.cells < stats.cells_brute_force // (2 if rule == CLASSIC else 1)


@rules
@pytest.mark.parametrize("seed", range(3))
def test_long_documents_where_tau_falls_mid_document(seed, rule):
    # documents of several thousand frames: tau falls every 128 blocks (separated_kth) and candidates are
    # dropped while the document is scanned, with more ends than the first candidate buffer holds
    rng = np.random.default_rng(300 + seed)
    docs = walks(rng, [6000, 9000, 7000], 3)
    q = docs[1][4000:4040] + rng.normal(scale=0.2, size=(40, 3))
    want = brute_force_excerpts(q, docs, 5, rule)
    got, stats = find_excerpts(q, docs, 5, rule=rule)
    assert got == want and stats.tau == want[-1].cost and stats.cells < stats.cells_brute_force


@rules
def test_hits_do_not_overlap_or_touch_and_an_embedded_copy_is_found_first(rule):
    rng = np.random.default_rng(4)
    docs = walks(rng, [400, 300], 10)
    q = docs[1][120:180] + rng.normal(scale=1e-3, size=(60, 10))
    hits, stats = find_excerpts(q, docs, 10, rule=rule)
    assert (hits[0].document, hits[0].start, hits[0].end) == (1, 120, 179)
    for a in hits:
        for b in hits:
            if a is not b and a.document == b.document:  # at least half the query's frames between them
                assert a.end + 30 < b.start or b.end + 30 < a.start
    assert [h.cost for h in hits] == sorted(h.cost for h in hits)


@rules
def test_the_merge_gap_keeps_the_next_hit_away_from_the_first(rule):
    # without the gap the 2nd hit is often the frames right after the 1st (the same performance again)
    rng = np.random.default_rng(12)
    y = walks(rng, [800], 3)[0]
    q = y[300:360] + rng.normal(scale=0.05, size=(60, 3))
    hits = brute_force_excerpts(q, [y], 10, rule)
    first = hits[0]
    assert abs(first.start - 300) <= 3 and abs(first.end - 359) <= 3
    assert all(h.end + rule.gap(60) < first.start or first.end + rule.gap(60) < h.start for h in hits[1:])


def test_documents_too_short_for_a_match_give_what_exists():
    q = np.zeros((5, 2))
    docs = [np.ones((3, 2)), np.ones((2, 2)), np.ones((1, 2))]  # 5 query frames need 3 frames at 2x, 2 at 3x
    for rule, found in ((CLASSIC, [0]), (ExcerptRule(), [0, 1])):
        hits, _ = find_excerpts(q, docs, 10, rule=rule)
        assert hits == brute_force_excerpts(q, docs, 10, rule) and sorted(h.document for h in hits) == found


def test_a_prepared_library_serves_many_queries_and_checks_dimensions():
    rng = np.random.default_rng(8)
    docs = walks(rng, [300, 500], 4)
    prepared = ExcerptDocuments(docs)
    for start in (10, 200):
        q = docs[1][start:start + 30]
        assert find_excerpts(q, prepared, 3)[0] == brute_force_excerpts(q, docs, 3)
    with pytest.raises(ValueError, match="dimensions"):
        find_excerpts(np.zeros((5, 3)), prepared, 3)


def test_shards_merge_to_the_same_hits():
    rng = np.random.default_rng(9)
    docs = walks(rng, rng.integers(50, 200, 9), 4)
    q = docs[5][30:60].copy()
    want = brute_force_excerpts(q, docs, 6)
    parts = [find_excerpts(q, docs[i:i + 3], 6, document_ids=range(i, i + 3))[0] for i in (0, 3, 6)]
    assert merge_excerpts(parts, 6) == want


@rules
@pytest.mark.data
def test_real_hdm05_take_pruned_equals_brute_force(shared_data, rule):
    from app.io.library.extract import file_features
    take = shared_data / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d"
    other = shared_data / "hdm05" / "c3d" / "HDM_mm_01-02_03_120.c3d"
    seqs = [file_features(path, ("a",), 30.0).sequences["a"].astype(np.float64) for path in (take, other)]
    q = seqs[0][400:520]  # 4 s of the bd take
    want = brute_force_excerpts(q, seqs, 10, rule)
    got, stats = find_excerpts(q, seqs, 10, rule=rule)
    assert got == want and (got[0].document, got[0].start, got[0].end, got[0].cost) == (0, 400, 519, 0.0)
    shortest, longest = rule.frames(120)  # 60-239 frames at 1/2x-2x, 40-358 at 1/3x-3x
    assert all(shortest <= h.end - h.start + 1 <= longest for h in got)
    assert stats.cells < stats.cells_brute_force  # the bounds prune on real motion
