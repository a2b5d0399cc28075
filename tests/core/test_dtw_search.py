"""All-pairs matrix against dtaidistance; exact top-k against the brute-force ranking."""

import numpy as np
import pytest
from dtaidistance import dtw_ndim
from hypothesis import given, settings
from hypothesis import strategies as st

from app.core.dtw import DtwLibrary, distance_matrix, distances_to, dtw_distance, top_k
from app.core.dtw.pair.abandon import pair_cost_tail
from app.core.dtw.search.bounds import (band_row_distances, column_bound, document_row_bounds, lb_keogh_document_envelope,
                                 lb_keogh_query_envelope, lb_kim, range_tables, sliding_envelope)
from app.core.dtw.pair.kernels import band_offsets, pair_cost


def library(rng, count, d, lo=2, hi=60, walk=True):
    docs = [rng.normal(size=(int(rng.integers(lo, hi)), d)) for _ in range(count)]
    return [x.cumsum(0) for x in docs] if walk else docs


@pytest.mark.parametrize("band", [None, 0, 5])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("d", [10, 15, 3])  # unrolled specialisations and the generic loop
def test_matrix_matches_dtaidistance(band, dtype, d):
    rng = np.random.default_rng(11)
    queries, docs = library(rng, 5, d), library(rng, 19, d)  # 19 docs: a partly empty lane batch
    got = distance_matrix([q.astype(dtype) for q in queries], [x.astype(dtype) for x in docs], band=band)
    assert got.dtype == dtype and got.shape == (5, 19)
    queries.append(queries[0][:1])  # a one-frame query: odd row count, a single last row
    window = None if band is None else band + 1
    got = distance_matrix([q.astype(dtype) for q in queries], [x.astype(dtype) for x in docs], band=band)
    want = np.array([[dtw_ndim.distance(q, x, window=window, inner_dist="euclidean", use_c=True) for x in docs]
                     for q in queries])
    np.testing.assert_allclose(got, want, rtol=1e-12 if dtype == np.float64 else 2e-5)


@pytest.mark.parametrize("normalization", ["path_length", "n_plus_m"])
def test_matrix_normalizations_match_pairwise(normalization):
    rng = np.random.default_rng(12)
    queries, docs = library(rng, 3, 4), library(rng, 10, 4)
    got = distance_matrix(queries, docs, band=3, normalization=normalization)
    want = [[dtw_distance(q, x, band=3, normalization=normalization) for x in docs] for q in queries]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    np.testing.assert_allclose(distances_to(queries[1], docs, 3, normalization), want[1], rtol=1e-12)


@pytest.mark.parametrize("band", [None, 0, 4])
def test_lower_bounds_never_exceed_the_distance(band):
    rng = np.random.default_rng(13)
    for _ in range(200):
        d = int(rng.integers(1, 6))
        q, c = rng.normal(size=(int(rng.integers(1, 30)), d)), rng.normal(size=(int(rng.integers(1, 30)), d))
        a, b = band_offsets(len(q), len(c), band)
        cost = dtw_distance(q, c, band=band)
        assert lb_kim(q, c) <= cost * (1 + 1e-12)
        assert lb_keogh_query_envelope(q, c, a, b, np.inf) <= cost * (1 + 1e-12)
        assert lb_keogh_document_envelope(q, c, a, b, np.inf) <= cost * (1 + 1e-12)


@pytest.mark.parametrize("band", [None, 0, 4])
def test_search_bounds_never_exceed_the_distance_and_match_the_plain_envelopes(band):
    rng = np.random.default_rng(15)
    for _ in range(200):
        d = int(rng.integers(1, 6))
        q, c = rng.normal(size=(int(rng.integers(1, 30)), d)), rng.normal(size=(int(rng.integers(1, 30)), d))
        a, b = band_offsets(len(q), len(c), band)
        cost = dtw_distance(q, c, band=band)
        tmin, tmax, log2 = range_tables(q)
        column = column_bound(c, tmin, tmax, log2, a, b)
        assert column <= cost * (1 + 1e-12)
        assert column >= lb_keogh_query_envelope(q, c, a, b, np.inf) * (1 - 1e-12)  # plus the extra cells
        rows, tail = np.empty(len(q)), np.zeros(len(q) + 1)
        box = np.stack([c.min(0), c.max(0)])
        row = document_row_bounds(q, c, box, a, b, -1 if band is None else band, np.empty((4, len(c), d)), rows,
                                  tail)
        assert row <= cost * (1 + 1e-12)
        np.testing.assert_allclose(tail[0], lb_keogh_document_envelope(q, c, a, b, np.inf), rtol=1e-12)
        np.testing.assert_allclose(tail[:-1], np.cumsum(rows[::-1])[::-1], rtol=1e-12)


@pytest.mark.parametrize("band", [0, 2, 3, 40])
def test_block_extrema_envelope_equals_the_sliding_window(band):
    rng = np.random.default_rng(16)
    for n, m in [(1, 1), (7, 30), (30, 7), (25, 25), (2, 40), (40, 2)]:
        a, b = band_offsets(n, m, band)
        q, c = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
        out = np.empty(n)
        band_row_distances(q, c, a, b, np.empty((4, m, 3)), out)
        lower, upper = sliding_envelope(c, n, a, b)
        want = np.sqrt((np.maximum(q - upper, 0) ** 2 + np.maximum(lower - q, 0) ** 2).sum(1))
        np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_tail_abandoning_kernel_is_bit_identical_to_the_pair_kernel(dtype):
    rng = np.random.default_rng(17)
    for band in (None, 3):
        for _ in range(30):
            q = rng.normal(size=(int(rng.integers(1, 90)), 10)).cumsum(0).astype(dtype)
            c = rng.normal(size=(int(rng.integers(1, 90)), 10)).cumsum(0).astype(dtype)
            a, b = band_offsets(len(q), len(c), band)
            ct = np.ascontiguousarray(c.T)
            want = pair_cost(q, ct, a, b, np.inf)
            assert pair_cost_tail(q, ct, a, b, np.inf, np.zeros(len(q) + 1)) == want
            tail = np.full(len(q) + 1, 1e9)
            tail[-1] = 0
            assert pair_cost_tail(q, ct, a, b, float(want), tail) == (want if len(q) == 1 else np.inf)


def test_keogh_bound_is_tight_for_identical_shapes_and_prunes():
    rng = np.random.default_rng(14)
    q = rng.normal(size=(50, 3)).cumsum(0)
    docs = [q + rng.normal(scale=s, size=q.shape) for s in np.linspace(0.01, 3, 60)]
    idx, dist, stats = top_k(q, docs, 3, band=3)
    assert idx.tolist() == [0, 1, 2]
    assert stats.dtw_completed < 20, stats  # most documents are never fully aligned


def brute_force(query, docs, k, band, normalization):
    full = np.array([dtw_distance(query, x, band=band, normalization=normalization) for x in docs])
    order = np.argsort(full, kind="stable")[:k]
    return order, full[order]


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 12), band=st.sampled_from([None, 0, 2, 10]),
       normalization=st.sampled_from(["none", "path_length", "n_plus_m"]), walk=st.booleans())
def test_top_k_equals_brute_force(seed, k, band, normalization, walk):
    rng = np.random.default_rng(seed)
    d = int(rng.integers(1, 5))
    query = library(rng, 1, d, walk=walk)[0]
    docs = library(rng, int(rng.integers(1, 40)), d, walk=walk)
    want_idx, want_dist = brute_force(query, docs, k, band, normalization)
    prepared = DtwLibrary(docs)
    flat = DtwLibrary.from_flat(np.concatenate([np.zeros((2, d))] + docs), np.cumsum([2] + [len(x) for x in docs]))
    for target in (docs, prepared, flat):
        idx, dist, stats = top_k(query, target, k, band=band, normalization=normalization)
        assert idx.tolist() == want_idx.tolist()
        assert dist.tolist() == want_dist.tolist()  # the pair kernel's values, bit for bit
        assert stats.n_documents == len(docs)
        assert stats.pruned_by_query_envelope + stats.pruned_by_document_envelope + stats.dtw_started == len(docs)


def test_top_k_breaks_ties_by_index_like_the_brute_force():
    q = np.zeros((5, 2))
    docs = [np.ones((5, 2)), np.zeros((3, 2)), np.ones((5, 2)), np.zeros((4, 2)), np.ones((5, 2))]
    idx, dist, _ = top_k(q, docs, 4)
    assert idx.tolist() == [1, 3, 0, 2]
    np.testing.assert_allclose(dist, [0, 0, 5 * np.sqrt(2), 5 * np.sqrt(2)])


def test_top_k_reports_its_bounds_and_refuses_bad_k():
    rng = np.random.default_rng(3)
    docs = library(rng, 5, 2)
    _, _, stats = top_k(docs[0], docs, 2, normalization="path_length")
    assert "n + m - 1" in stats.bounds and "no band" in stats.bounds
    with pytest.raises(ValueError, match="k must be"):
        top_k(docs[0], docs, 0)


@pytest.mark.parametrize("band", [None, 3])
def test_top_k_float32_equals_float32_brute_force(band):
    rng = np.random.default_rng(21)
    docs = [x.astype(np.float32) for x in library(rng, 60, 10)]
    query = docs[7] + np.float32(0.01)
    idx, dist, _ = top_k(query, docs, 10, band=band)
    full = distance_matrix([query], docs, band=band)[0]
    assert idx.tolist() == np.argsort(full, kind="stable")[:10].tolist()
    np.testing.assert_allclose(dist, full[idx], rtol=1e-5)


def test_top_k_on_many_similar_documents_prunes_and_stays_exact():
    rng = np.random.default_rng(22)
    base = rng.normal(size=(40, 10)).cumsum(0)
    docs = [(base[: int(rng.integers(25, 40))] + rng.normal(scale=rng.uniform(0.05, 2), size=(1, 10))
             + rng.normal(scale=0.3, size=(1, 1))).astype(np.float32) for _ in range(300)]
    docs[17] = docs[3].copy()  # an exact tie: the smaller index first
    lib = DtwLibrary(docs)
    query = docs[3] + np.float32(0.01)
    for band in (None, 4):
        idx, dist, stats = top_k(query, lib, 10, band=band)
        full = np.array([dtw_distance(query, x, band=band) for x in docs])
        order = np.argsort(full, kind="stable")[:10]
        assert idx.tolist() == order.tolist() and dist.tolist() == full[order].tolist()
        assert stats.dtw_started < len(docs)


def test_prepared_library_layout_and_distances():
    rng = np.random.default_rng(23)
    docs = library(rng, 13, 3)
    lib = DtwLibrary(docs)
    assert len(lib) == 13 and lib.dtype == np.float64 and lib.d == 3
    assert lib.lengths.tolist() == [len(x) for x in docs] and not lib.flat.flags.writeable
    k = 5
    np.testing.assert_array_equal(lib.sequence(k), docs[k])
    start = lib.d * lib.offsets[k]
    np.testing.assert_array_equal(lib.transposed[start:start + docs[k].size].reshape(3, -1), docs[k].T)
    np.testing.assert_array_equal(lib.boxes[k], [docs[k].min(0), docs[k].max(0)])
    assert docs[0].flags.writeable  # the caller's arrays are left alone
    query = docs[2][::2] + 0.1
    for band in (None, 3):
        for normalization in ("none", "path_length", "n_plus_m"):
            want = distances_to(query, docs, band, normalization)
            np.testing.assert_allclose(distances_to(query, lib, band, normalization), want, rtol=1e-12)
    assert DtwLibrary(docs[:1], np.float32).dtype == np.float32


def test_prepared_library_refuses_bad_input():
    with pytest.raises(ValueError, match="empty"):
        DtwLibrary([])
    with pytest.raises(ValueError, match="from_flat"):
        DtwLibrary(np.ones((3, 2)))  # one array is not a list of documents
    with pytest.raises(ValueError, match="NaN"):
        DtwLibrary([np.ones((3, 2)), np.full((2, 2), np.nan)])
    with pytest.raises(ValueError, match="features per frame"):
        DtwLibrary([np.ones((3, 2)), np.ones((3, 4))])
    with pytest.raises(ValueError, match="rise strictly"):
        DtwLibrary.from_flat(np.ones((5, 2)), [0, 3, 3, 5])
    with pytest.raises(ValueError, match="rise strictly"):
        DtwLibrary.from_flat(np.ones((5, 2)), [0, 6])
    with pytest.raises(ValueError, match="offsets must be"):
        DtwLibrary.from_flat(np.ones((5, 2)), [0.0, 5.0])
    lib = DtwLibrary([np.ones((3, 2))])
    with pytest.raises(ValueError, match="query has 3 features"):
        top_k(np.ones((4, 3)), lib, 1)


def test_prepared_library_wraps_a_memory_mapped_store_without_copying(tmp_path):
    rng = np.random.default_rng(24)
    docs = [x.astype(np.float32) for x in library(rng, 9, 4)]
    np.save(tmp_path / "store.npy", np.concatenate(docs))
    store = np.load(tmp_path / "store.npy", mmap_mode="r")
    offsets = np.cumsum([0] + [len(x) for x in docs])
    lib = DtwLibrary.from_flat(store[offsets[2]:], offsets[2:] - offsets[2])
    assert np.shares_memory(lib.flat, store) and len(lib) == 7 and lib.dtype == np.float32
    query = docs[4] + np.float32(0.05)
    want = top_k(query, docs[2:], 3)
    got = top_k(query, lib, 3)
    assert got[0].tolist() == want[0].tolist() and got[1].tolist() == want[1].tolist()
