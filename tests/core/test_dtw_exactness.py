"""Every DTW kernel against the plain reference, bit for bit (``==``), in float64 and float32.

These tests run in the normal suite on the host CPU and again in subprocesses
under other compile targets (``tests/core/test_dtw_targets.py``): a CPU without
FMA (``NUMBA_CPU_NAME=generic``) and an AVX2 one, so the promise "identical on
every CPU" is checked, not assumed.
"""

import numpy as np
import pytest

from app.core.dtw import distance_matrix, distances_to, dtw_distance, reference, subsequence_dtw, top_k, warping_path
from app.core.dtw.batch.lanes import CHUNK, WAVE_MIN_FRAMES, WAVE_MIN_ROWS
from app.core.dtw.pair.abandon import pair_cost_tail
from app.core.dtw.pair.kernels import band_offsets, pair_cost, pair_cost_path_length

DTYPES = [np.float64, np.float32]
# single rows, partial and full blocks of 8 rows, d unrolled (10, 15) and generic (1, 3, 7)
CASES = [(1, 1, 1), (1, 9, 10), (9, 1, 3), (8, 8, 10), (17, 40, 15), (40, 23, 7), (77, 120, 10), (130, 97, 1)]


def walk(seed, n, d, dtype):
    return np.random.default_rng(seed).normal(size=(n, d)).cumsum(0).astype(dtype)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("band", [None, 0, 3])
def test_pair_kernels_equal_the_reference(dtype, band):
    for n, m, d in CASES:
        q, y = walk(n, n, d, dtype), walk(m + 1, m, d, dtype)
        want = reference.dtw_cost(q, y, band)
        a, b = band_offsets(n, m, band)
        ct = np.ascontiguousarray(y.T)
        assert pair_cost(q, ct, a, b, np.inf) == want, (n, m, d)
        assert pair_cost_tail(q, ct, a, b, np.inf, np.zeros(n + 1)) == want, (n, m, d)
        assert dtw_distance(q, y, band=band) == want
        path, cost = warping_path(q, y, band=band)
        ref_path, ref_cost = reference.dtw_path(q, y, band)
        assert cost == ref_cost and np.array_equal(path, ref_path)
        cost, length = pair_cost_path_length(q, ct, a, b, np.inf)
        assert cost == want and length == len(ref_path)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("band", [None, 5])
def test_lanes_and_matrix_equal_the_reference(dtype, band):
    rng = np.random.default_rng(3)
    queries = [walk(int(n), int(n), 10, dtype) for n in (1, 12, 49)]
    docs = [walk(100 + int(m), int(m), 10, dtype) for m in rng.integers(1, 90, 19)]
    want = np.array([[reference.dtw_cost(q, y, band) for y in docs] for q in queries])
    assert np.array_equal(distance_matrix(queries, docs, band=band), want)
    assert np.array_equal(distances_to(queries[1], docs, band=band), want[1])


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("band", [None, 0, 7])
def test_lanes_over_several_column_chunks_equal_the_reference(dtype, band):
    # documents of up to three chunks and more: rows carried from chunk to chunk, bands that leave a
    # chunk in mid-row or skip it, lanes of one batch ending in different chunks; d unrolled and generic
    rng = np.random.default_rng(11)
    for d in (10, 3):
        queries = [walk(int(n) + d, int(n), d, dtype) for n in (1, 47, 130)]
        docs = [walk(300 + int(m), int(m), d, dtype) for m in rng.integers(1, 3 * CHUNK + 5, 11)]
        want = np.array([[reference.dtw_cost(q, y, band) for y in docs] for q in queries])
        assert np.array_equal(distance_matrix(queries, docs, band=band), want), d


@pytest.mark.parametrize("dtype", DTYPES)
def test_lanes_handing_long_pairs_to_the_wavefront_equal_the_reference(dtype):
    # three documents in a batch of eight lanes: padding enough for the wavefront on every target
    queries = [walk(1, WAVE_MIN_ROWS + 3, 10, dtype)]
    docs = [walk(2 + k, WAVE_MIN_FRAMES + 17 * k, 10, dtype) for k in range(3)]
    want = np.array([[reference.dtw_cost(q, y, 9) for y in docs] for q in queries])
    assert np.array_equal(distance_matrix(queries, docs, band=9), want)


@pytest.mark.parametrize("dtype", DTYPES)
def test_long_pairs_in_a_full_batch_equal_the_reference(dtype):
    # eight documents of nearly one length (padding ~1.01): the lanes kernel keeps them where the
    # wavefront is not faster (AVX2, SSE2), the wavefront takes them on AVX-512
    queries = [walk(5, WAVE_MIN_ROWS + 5, 10, dtype)]
    docs = [walk(20 + k, WAVE_MIN_FRAMES + k, 10, dtype) for k in range(8)]
    want = np.array([[reference.dtw_cost(q, y, band) for y in docs] for q in queries for band in (None, 4)])
    got = np.concatenate([distance_matrix(queries, docs, band=band) for band in (None, 4)])
    assert np.array_equal(got, want.reshape(got.shape))


@pytest.mark.parametrize("dtype", DTYPES)
def test_top_k_returns_the_reference_values(dtype):
    docs = [walk(200 + k, 20 + 3 * k, 10, dtype) for k in range(30)]
    q = walk(7, 33, 10, dtype)
    full = np.array([reference.dtw_cost(q, y, 4) for y in docs], dtype=np.float64)
    idx, dist, _ = top_k(q, docs, 5, band=4)
    order = np.argsort(full, kind="stable")[:5]
    assert idx.tolist() == order.tolist() and dist.tolist() == full[order].tolist()


@pytest.mark.parametrize("dtype", DTYPES)
def test_subsequence_equals_the_reference(dtype):
    for n, m, d in [(1, 5, 3), (6, 40, 10), (25, 200, 15), (9, 9, 1)]:
        q, y = walk(n, n, d, dtype), walk(m, m, d, dtype)
        assert subsequence_dtw(q, y) == tuple(x.item() if hasattr(x, "item") else x
                                              for x in reference.subsequence_match(q, y))


@pytest.mark.parametrize("tempo, cost", [(2, "accumulated"), (3, "per-frame"), (3, "normalized"), (3, "accumulated"),
                                         (2, "normalized"), (2, "per-frame")])
def test_excerpt_kernels_equal_the_reference(tempo, cost):
    """The excerpt search's <8 x double> block kernel and its float32 <16 x float> bound, on this target."""
    from app.core.dtw import excerpt_warping_path
    from app.core.dtw.excerpt.rule import ExcerptRule
    from app.core.dtw.excerpt.scan import dense_scan, padded_transpose
    from app.core.dtw.excerpt.search import brute_force_excerpts, find_excerpts
    rule = ExcerptRule(tempo, cost)
    for n, m, d in CASES + [(30, 700, 15), (25, 900, 10)]:
        q, y = walk(n, n, d, np.float64), walk(m + 1, m, d, np.float64)
        if rule.weighted:
            want, starts = reference.slope_normalized(q, y, rule.runs)
        elif rule.free_horizontal:
            want, starts = reference.slope_per_frame(q, y, rule.runs)
        else:
            want, starts = reference.slope_subsequence(q, y, rule.runs)
        cand = np.empty((m + 8, 4))
        count = dense_scan(q, padded_transpose(y), m, 0, cand, 0, rule.runs, rule.mode)
        ends = cand[:count, 3].astype(int)
        assert np.array_equal(cand[:count, 0], want[ends]) and np.array_equal(cand[:count, 2], starts[ends])
        assert np.isinf(np.delete(want, ends)).all(), (n, m, d)
        hits = brute_force_excerpts(q, [y, y[::-1].copy()], 4, rule)
        assert find_excerpts(q, [y, y[::-1].copy()], 4, rule=rule)[0] == hits
        for hit in hits[:1]:
            excerpt = [y, y[::-1]][hit.document][hit.start:hit.end + 1]
            assert excerpt_warping_path(q, excerpt, rule)[1] == hit.cost


def test_the_kernels_are_built_for_the_expected_target():
    # set by tests/core/test_dtw_targets.py: proves numba honoured NUMBA_CPU_NAME / NUMBA_CPU_FEATURES
    import os

    from app.core.dtw.codegen import target
    expected = os.environ.get("XMODAL_EXPECT_DTW_TARGET")
    described = target.describe()
    if expected:
        fused, width = expected.split(",")
        assert (described["fused_multiply_add"], described["vector_bytes"]) == (fused == "fma", int(width))
    assert described["vector_bytes"] in (16, 32, 64)
