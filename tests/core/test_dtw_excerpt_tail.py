"""The pruned scan's fine tail bound (:mod:`app.core.dtw.excerpt.tail`): a lower bound, and exact hits with it.

The bound is valid when ``R(i, h)`` is at most what rows ``i .. n - 1`` of any
path entering row ``i`` in quarter ``h`` pay: checked against the least such sum
over a relaxed path set (each row's entry 0-3 frames right of the last one's),
which every slope-limited path is in.  Then the scan is run where the fine bound
is in use (``chunk_bound`` returns True), on adversarial inputs: documents
holding the query at varying tempo (1/3x to 3x within one excerpt), exact
repeats (equal costs at many ends), documents a few frames long, k larger
than the matches there are; hits, costs and starts must be the brute force's.
"""

import numpy as np
import pytest

from app.core.dtw.excerpt.bound import SPAN, block_boxes, query_boxes, shrink, tails
from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.excerpt.scan import dense_scan, padded_transpose, pruned_scan
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts
from app.core.dtw.excerpt.tail import (FINE_GROUP, FINE_MARGIN, QUARTER, above32, below32, chunk_bound,
                                       document_quarters, fine_segment, point_boxes, quarter_boxes)

RULES = [CLASSIC, ExcerptRule(), ExcerptRule(3, "normalized"), ExcerptRule(2, "normalized"),
         ExcerptRule(3, "accumulated"), ExcerptRule(2, "per-frame")]
rules = pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.tempo}x-{r.cost}")


def fine_tails(q, y):
    """The fine bound ``R`` (n + 1, quarters) of a whole document, as the scan builds it for one chunk."""
    n, d = q.shape
    ct = padded_transpose(y)
    frames = ct.shape[1]
    box_lo = np.empty((d, frames // QUARTER + SPAN), dtype=np.float32)
    box_hi = np.empty_like(box_lo)
    width = quarter_boxes(ct, len(y), 0, frames, box_lo, box_hi)
    rev = np.empty((n + 1, width + 1), dtype=np.float32)
    p_lo, p_hi = point_boxes(q)
    tails(n, p_lo, p_hi, box_lo, box_hi, 0, width, rev, shrink(n, d), 1)
    return rev, width


def relaxed_rest(q, y):
    """``B(i, j)``: the least sum of one cell per row ``i .. n - 1``, each row's cell 0-3 frames right of the last."""
    n, m = len(q), len(y)
    cost = np.sqrt(((q[:, None, :] - y[None, :, :]) ** 2).sum(axis=2))
    rest = np.zeros((n + 1, m + 3))
    rest[:n, m:] = np.inf
    for i in range(n - 1, -1, -1):
        ahead = np.min(np.stack([rest[i + 1, t:t + m] for t in range(4)]), axis=0)
        rest[i, :m] = cost[i] + ahead
    return rest[:n, :m]


@pytest.mark.parametrize("seed", range(20))
def test_the_fine_bound_is_below_the_rest_of_every_path(seed):
    rng = np.random.default_rng(seed)
    d = int(rng.choice([1, 3, 10, 15]))
    y = rng.normal(size=(int(rng.integers(1, 300)), d)).cumsum(0) * rng.choice([1e-3, 1.0, 1e3])
    q = y[:int(rng.integers(1, 40))][::-1] + rng.normal(scale=0.1, size=(1, d))
    q = np.ascontiguousarray(q)
    rev, width = fine_tails(q, y)
    rest = relaxed_rest(q, y)
    for h in range(width):
        frames = slice(h * QUARTER, min(len(y), (h + 1) * QUARTER))
        if frames.start < len(y):
            assert np.all(rev[:len(q), h] <= rest[:, frames].min(axis=1))
        else:
            assert np.all(rev[:len(q), h] == np.inf)  # a quarter of padding: no path enters it
    assert np.all(rev[len(q), :width] == 0)


def test_float32_boxes_hold_their_float64_values():
    values = np.array([0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 1e-40, 3.4e37, -3.4e37, np.pi, 1 / 3, -2 / 3])
    for x in values:
        assert float(below32(x)) <= x <= float(above32(x))
    lo, hi = point_boxes(values.reshape(-1, 2))
    assert np.all(lo.astype(float).ravel() <= values) and np.all(values <= hi.astype(float).ravel())


def test_quarter_boxes_hold_only_the_document_frames():
    y = np.arange(10, dtype=float)[:, None] * [1.0, -1.0]
    ct = padded_transpose(y)  # frames 10-15 are zero padding
    lo = np.empty((2, 4 + SPAN), dtype=np.float32)
    hi = np.empty_like(lo)
    assert quarter_boxes(ct, 10, 0, 16, lo, hi) == 4
    small, large = np.array([0, 4, 8]), np.array([3, 7, 9])  # 9, not the padding's 0
    assert np.all(lo[0, :3] <= small) and np.all(hi[0, :3] >= large)  # rounded outwards, by a hair
    assert np.allclose(lo[0, :3], small, atol=1e-6) and np.allclose(hi[0, :3], large, atol=1e-6)
    assert np.all(lo[1, :3] <= -large) and np.allclose(lo[1, :3], -large, atol=1e-6)
    assert lo[0, 3] == np.inf and hi[0, 3] == -np.inf  # no frame: the empty box


def tempo_varied(clip, rng, speeds=(1 / 3, 3.0)):
    """``clip`` resampled with a tempo that drifts between ``speeds`` along it (within one excerpt)."""
    rate = np.exp(np.linspace(np.log(speeds[0]), np.log(speeds[1]), len(clip)))[rng.permutation(len(clip))]
    rate = np.convolve(rate, np.ones(9) / 9, mode="same")
    t = np.concatenate([[0], np.cumsum(rate)])
    t = t[t <= len(clip) - 1]
    return np.stack([np.interp(t, np.arange(len(clip)), clip[:, k]) for k in range(clip.shape[1])], axis=1)


def fine_in_use(q, y, tau, rule):
    """Whether the scan of ``y`` under ``tau`` uses the fine bound in its first chunk."""
    n, d = q.shape
    ct = padded_transpose(y)
    lo, hi = block_boxes(ct, len(y))
    q_lo, q_hi = query_boxes(q)
    nb = lo.shape[1] - SPAN
    most = (1, n + (rule.runs + 1) * (n - 1) + 1, n)[rule.mode]
    chunk = min(1024, nb)
    coarse = np.empty((n + 1, chunk + n + 2), dtype=np.float32)
    return chunk_bound(nb, 0, chunk, lo, hi, q_lo, q_hi, tau * most, shrink(n, d), coarse)[0]


@rules
@pytest.mark.parametrize("seed", range(6))
def test_tempo_varied_copies_pruned_with_the_fine_bound_equal_the_brute_force(seed, rule):
    rng = np.random.default_rng(700 + seed)
    d = int(rng.choice([3, 15]))
    source = rng.normal(size=(60, d)).cumsum(0)
    docs = []
    for _ in range(3):  # copies at drifting tempo between noise and repeats of the query itself
        parts = [rng.normal(size=(int(rng.integers(20, 200)), d)).cumsum(0) * 0.3]
        for _ in range(int(rng.integers(2, 6))):
            parts += [tempo_varied(source, rng) * rng.uniform(0.9, 1.1) + rng.normal(scale=0.5, size=(1, d)),
                      source.copy(), rng.normal(size=(int(rng.integers(1, 50)), d)).cumsum(0)]
        docs.append(np.concatenate(parts))
    docs += [source[:int(rng.integers(1, 8))], source[:rule.frames(40)[0]]]  # a few frames; just a shortest match
    q = np.ascontiguousarray(source[10:50] * 1.05)
    k = int(rng.integers(3, 12))
    want = brute_force_excerpts(q, docs, k, rule)
    tau = want[-1].cost
    assert any(fine_in_use(q, doc, tau, rule) for doc in docs)  # the fine bound is the one exercised
    prepared = ExcerptDocuments(docs)
    assert find_excerpts(q, prepared, k, tau=tau, rule=rule)[0] == want
    assert find_excerpts(q, prepared, k, rule=rule, seed=False)[0] == want
    assert find_excerpts(q, prepared, k, rule=rule, seed=True)[0] == want


@rules
@pytest.mark.parametrize("seed", range(4))
def test_equal_costs_at_many_ends_and_k_beyond_the_matches(seed, rule):
    # a document of exact repeats of one segment: the same cost at an end of every repeat (ties broken by
    # document and end); k larger than the separate matches there are, so every end within tau is needed
    rng = np.random.default_rng(800 + seed)
    segment = rng.normal(size=(30, 4)).cumsum(0)
    docs = [np.concatenate([segment] * int(rng.integers(3, 9))), segment.copy(), segment[:5]]
    q = np.ascontiguousarray(segment[3:27])
    k = 40
    want = brute_force_excerpts(q, docs, k, rule)
    assert len(want) < k
    for tau in (np.inf, want[-1].cost):
        assert find_excerpts(q, ExcerptDocuments(docs), k, tau=tau, rule=rule)[0] == want


@rules
@pytest.mark.parametrize("seed", range(8))
def test_pruned_scan_with_the_fine_bound_finds_exactly_the_ends_within_tau(seed, rule):
    rng = np.random.default_rng(900 + seed)
    d = int(rng.choice([2, 10, 15]))
    source = rng.normal(size=(50, d)).cumsum(0)
    y = np.concatenate([rng.normal(size=(int(rng.integers(50, 300)), d)).cumsum(0) * 0.2,
                        tempo_varied(source, rng), rng.normal(size=(int(rng.integers(1, 200)), d)).cumsum(0)])
    q = np.ascontiguousarray(source[5:45] + rng.normal(scale=0.3, size=(40, d)))
    cand = np.empty((len(y) + 8, 4))
    exact = cand[:dense_scan(q, padded_transpose(y), len(y), 0, cand, 0, rule.runs, rule.mode)].copy()
    tau = float(np.quantile(exact[:, 0], rng.uniform(0.05, 0.5)))
    assert fine_in_use(q, y, tau, rule)
    count = pruned_scan(q, padded_transpose(y), len(y), *block_boxes(padded_transpose(y), len(y)),
                        *document_quarters(padded_transpose(y), len(y)),
                        *query_boxes(q), 0, 10 ** 9, np.array([tau]), 1e-9, cand, 0, np.zeros(3, dtype=np.int64),
                        rule.runs, rule.mode, rule.gap(len(q)))
    found = cand[:count]
    kept = found[found[:, 0] <= tau]
    want = exact[exact[:, 0] <= tau]
    assert np.array_equal(kept[np.argsort(kept[:, 3])], want[np.argsort(want[:, 3])])


@pytest.mark.parametrize("rule", [ExcerptRule(), ExcerptRule(2, "accumulated")], ids=lambda r: f"{r.tempo}x-{r.cost}")
@pytest.mark.parametrize("seed", range(3))
def test_matches_across_chunk_boundaries_are_exact_with_the_fine_bound(seed, rule):
    # chunks of 1024 blocks (8192 frames) overlap by n blocks: copies of the query straddle the boundaries
    rng = np.random.default_rng(950 + seed)
    d = 6
    source = rng.normal(size=(40, d)).cumsum(0)
    y = rng.normal(size=(8192 * 2 + 3000, d)).cumsum(0) * 0.3
    for boundary in (8192, 16384):
        for offset in (-45, -20, -3, 0, 5):
            piece = tempo_varied(source, rng, (0.5, 2.0)) + rng.normal(scale=0.3, size=(1, d))
            a = boundary + offset * 3
            y[a:a + len(piece)] = piece
    q = np.ascontiguousarray(source + rng.normal(scale=0.2, size=source.shape))
    ct = padded_transpose(y)
    cand = np.empty((len(y) + 8, 4))
    exact = cand[:dense_scan(q, ct, len(y), 0, cand, 0, rule.runs, rule.mode)].copy()
    tau = float(np.quantile(exact[:, 0], 0.2))  # the coarse bound leaves over a quarter of the blocks startable
    assert fine_in_use(q, y, tau, rule)
    count = pruned_scan(q, ct, len(y), *block_boxes(ct, len(y)), *document_quarters(ct, len(y)), *query_boxes(q), 0,
                        10 ** 9, np.array([tau]), 1e-9, cand, 0, np.zeros(3, dtype=np.int64), rule.runs, rule.mode,
                        rule.gap(len(q)))
    found = cand[:count]
    kept = found[found[:, 0] <= tau]
    want = exact[exact[:, 0] <= tau]
    assert np.any((want[:, 3] > 8192 - 8) & (want[:, 2] < 8192))  # a match within tau straddles a boundary
    assert np.array_equal(kept[np.argsort(kept[:, 3])], want[np.argsort(want[:, 3])])


@pytest.mark.parametrize("seed", range(12))
def test_a_lazily_built_fine_segment_is_below_the_rest_of_every_path(seed):
    # a segment from a startable block over its run, ended by the coarse bound's column (or by the chunk's end):
    # on every block it reports as filled, its start and row values stay below what any path still pays
    rng = np.random.default_rng(1200 + seed)
    d = int(rng.choice([1, 3, 10]))
    y = rng.normal(size=(int(rng.integers(300, 700)), d)).cumsum(0)
    n = int(rng.integers(2, 40))
    q = np.ascontiguousarray(y[:n][::-1] + rng.normal(scale=0.3, size=(1, d)))
    ct = padded_transpose(y)
    lo, hi = block_boxes(ct, len(y))
    nb = lo.shape[1] - SPAN
    q_lo, q_hi = query_boxes(q)
    p_lo, p_hi = point_boxes(q, FINE_GROUP)
    scale = shrink(n, d)
    coarse = np.empty((n + 1, nb + n + 2), dtype=np.float32)
    chunk_bound(nb, 0, nb, lo, hi, q_lo, q_hi, 0.0, scale, coarse)
    raw = float(np.quantile(coarse[0, :nb], rng.uniform(0.05, 0.6)))
    fine = np.full((n + 1, 2 * (nb + n) + 2), np.nan, dtype=np.float32)
    low = np.empty((n, 2 * (nb + n) + SPAN), dtype=np.float32)
    f_lo, f_hi = document_quarters(ct, len(y))
    rest = relaxed_rest(q, y)
    edges = 0
    for col in np.flatnonzero(coarse[0, :nb] <= raw)[:6]:
        stop = fine_segment(f_lo, f_hi, 0, nb, nb, int(col), raw, coarse, fine, p_lo, p_hi, low, scale)
        assert col < stop <= nb
        edges += stop < nb
        for h in range(2 * col, 2 * stop + 1):
            frames = slice(h * QUARTER, min(len(y), (h + 1) * QUARTER))
            values = fine[:n, h]
            assert not np.any(np.isnan(values))
            if frames.start < len(y):
                assert np.all(values <= rest[:, frames].min(axis=1))
        assert np.all(fine[n, 2 * col:2 * stop + 1] == 0)
    assert edges or seed % 3  # most draws end a segment inside the chunk: the coarse column is exercised


def test_segments_end_at_the_coarse_column_inside_a_chunk_and_at_the_chunk_end_past_it():
    rng = np.random.default_rng(5)
    y = rng.normal(size=(2000, 3)).cumsum(0)
    q = np.ascontiguousarray(y[100:120])
    n = len(q)
    ct = padded_transpose(y)
    lo, hi = block_boxes(ct, len(y))
    nb = lo.shape[1] - SPAN
    q_lo, q_hi = query_boxes(q)
    p_lo, p_hi = point_boxes(q, FINE_GROUP)
    coarse = np.empty((n + 1, nb + n + 2), dtype=np.float32)
    chunk_bound(nb, 0, nb, lo, hi, q_lo, q_hi, 0.0, shrink(n, 3), coarse)
    args = (np.empty((n + 1, 2 * (nb + n) + 2), dtype=np.float32), p_lo, p_hi,
            np.empty((n, 2 * (nb + n) + SPAN), dtype=np.float32), shrink(n, 3))
    f_lo, f_hi = document_quarters(ct, len(y))
    only_first = np.nextafter(coarse[0, 0], np.float32(np.inf))  # a raw threshold at block 0's own bound
    none_after = coarse[0, :nb] > only_first
    if none_after[1:40].all():  # a lone startable block: the segment ends its margin after it
        assert fine_segment(f_lo, f_hi, 0, nb, nb, 0, float(only_first), coarse, *args) == 1 + FINE_MARGIN // 2
    # every block startable: the run reaches the chunk's last block, so the segment runs to its end
    assert fine_segment(f_lo, f_hi, 0, nb, nb, 0, np.inf, coarse, *args) == nb
