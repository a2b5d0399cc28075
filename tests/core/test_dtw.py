"""Pairwise DTW, warping path and subsequence DTW against dtaidistance and brute force."""

import numpy as np
import pytest
from dtaidistance import dtw_ndim

from app.core.dtw import distance_matrix, dtw_distance, subsequence_dtw, warping_path
from app.core.dtw.batch.lanes import WAVE_MIN_FRAMES, WAVE_MIN_ROWS
from app.core.dtw.pair.abandon import pair_cost_tail
from app.core.dtw.pair.kernels import band_offsets, pair_cost


def reference(a, b, band=None):
    """dtaidistance's C code with the Euclidean inner distance is exactly our definition."""
    window = None if band is None else band + 1
    return dtw_ndim.distance(np.asarray(a, float), np.asarray(b, float), window=window,
                             inner_dist="euclidean", use_c=True)


def naive(a, b):
    """Textbook full-matrix DTW, for the cases the peers do not cover."""
    n, m = len(a), len(b)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            acc[i + 1, j + 1] = np.linalg.norm(a[i] - b[j]) + min(acc[i, j], acc[i, j + 1], acc[i + 1, j])
    return acc[n, m]


# the pair kernel takes 8 query rows per block: full, partial and single-row blocks, bands narrower than a block
SHAPES = [(1, 1), (1, 7), (7, 1), (2, 2), (5, 9), (17, 6), (40, 40), (33, 80), (120, 45), (203, 131)]


@pytest.mark.parametrize("n,m", SHAPES)
@pytest.mark.parametrize("d", [1, 3, 10, 15])
@pytest.mark.parametrize("band", [None, 0, 1, 4])
def test_distance_matches_dtaidistance_float64(n, m, d, band):
    rng = np.random.default_rng(n * 1000 + m * 10 + d)
    a, b = rng.normal(size=(n, d)), rng.normal(size=(m, d))
    assert dtw_distance(a, b, band=band) == pytest.approx(reference(a, b, band), rel=1e-12)


@pytest.mark.parametrize("n,m", SHAPES)
@pytest.mark.parametrize("band", [None, 2])
def test_float32_agrees_with_float64(n, m, band):
    rng = np.random.default_rng(n + 7 * m)
    a, b = rng.normal(size=(n, 10)), rng.normal(size=(m, 10))
    value32 = dtw_distance(a.astype(np.float32), b.astype(np.float32), band=band)
    assert value32 == pytest.approx(reference(a, b, band), rel=1e-5)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("band", [None, 0, 3, 11])
def test_wavefront_pair_kernel_equals_the_row_kernel_bit_for_bit(dtype, band):
    # pair_cost (8 rows in SIMD lanes along a wavefront) and pair_cost_tail (row by row) do the same
    # arithmetic in the same order; abandoning gives inf exactly when some whole row exceeds the threshold
    rng = np.random.default_rng(41 if band is None else band)
    zeros = np.zeros
    for n, m, d in [(1, 30, 10), (8, 8, 10), (9, 70, 15), (64, 19, 3), (77, 120, 10), (130, 97, 1)]:
        q = rng.normal(size=(n, d)).cumsum(0).astype(dtype)
        ct = np.ascontiguousarray(rng.normal(size=(m, d)).cumsum(0).astype(dtype).T)
        a, b = band_offsets(n, m, band)
        want = pair_cost_tail(q, ct, a, b, np.inf, zeros(n + 1))
        assert pair_cost(q, ct, a, b, np.inf) == want
        for threshold in (0.3 * want, 0.9 * want, want, 2 * want):
            assert pair_cost(q, ct, a, b, threshold) == pair_cost_tail(q, ct, a, b, threshold, zeros(n + 1))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("band", [None, 7])
def test_matrix_of_long_sequences_matches_dtaidistance(dtype, band):
    # long enough that the lanes kernel hands its lanes to the wavefront kernel
    rng = np.random.default_rng(17)
    queries = [rng.normal(size=(int(n), 10)).cumsum(0) for n in (WAVE_MIN_ROWS, WAVE_MIN_ROWS + 45)]
    docs = [rng.normal(size=(int(m), 10)).cumsum(0) for m in rng.integers(WAVE_MIN_FRAMES - 40, 400, 10)]
    got = distance_matrix([x.astype(dtype) for x in queries], [x.astype(dtype) for x in docs], band=band)
    want = np.array([[reference(q, x, band) for x in docs] for q in queries])
    np.testing.assert_allclose(got, want, rtol=1e-12 if dtype == np.float64 else 2e-5)
    pairs = [[dtw_distance(q.astype(dtype), x.astype(dtype), band=band) for x in docs] for q in queries]
    assert np.array_equal(got, np.array(pairs, dtype=dtype))  # lanes and pair kernel agree bit for bit


def test_matches_textbook_recurrence_and_is_symmetric():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(13, 2)), rng.normal(size=(21, 2))
    assert dtw_distance(a, b) == pytest.approx(naive(a, b), rel=1e-12)
    assert dtw_distance(a, b) == pytest.approx(dtw_distance(b, a), rel=1e-12)
    assert dtw_distance(a, a) == 0.0


def test_band_only_increases_the_cost_and_full_band_is_unconstrained():
    t = np.linspace(0, 4 * np.pi, 60)[:, None]
    a, b = np.hstack([np.sin(t), np.cos(t)]), np.hstack([np.sin(t - 1.5), np.cos(t - 1.5)])  # time-shifted
    costs = [dtw_distance(a, b, band=r) for r in (0, 2, 8, 60)]
    assert all(x >= y - 1e-12 for x, y in zip(costs, costs[1:]))
    assert costs[0] > costs[-1]
    assert costs[-1] == pytest.approx(dtw_distance(a, b), rel=1e-12)


@pytest.mark.parametrize("n,m", SHAPES)
@pytest.mark.parametrize("band", [None, 0, 3])
def test_path_is_valid_and_its_cost_is_the_distance(n, m, band):
    rng = np.random.default_rng(3 * n + m)
    a, b = rng.normal(size=(n, 4)), rng.normal(size=(m, 4))
    path, cost = warping_path(a, b, band=band)
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1)
    if band is not None:
        a_off, b_off = band + max(0, n - m), band + max(0, m - n)
        assert np.all(path[:, 1] >= path[:, 0] - a_off) and np.all(path[:, 1] <= path[:, 0] + b_off)
    along = np.linalg.norm(a[path[:, 0]] - b[path[:, 1]], axis=1).sum()
    assert along == pytest.approx(cost, rel=1e-12)
    assert cost == pytest.approx(dtw_distance(a, b, band=band), rel=1e-12)
    assert dtw_distance(a, b, band=band, normalization="path_length") == pytest.approx(cost / len(path), rel=1e-12)


def test_normalizations():
    rng = np.random.default_rng(8)
    a, b = rng.normal(size=(12, 3)), rng.normal(size=(19, 3))
    cost = dtw_distance(a, b)
    assert dtw_distance(a, b, normalization="n_plus_m") == pytest.approx(cost / 31)
    per_cell = dtw_distance(a, b, normalization="path_length")
    assert cost / (12 + 19 - 1) <= per_cell <= cost / 19
    with pytest.raises(ValueError, match="normalization must be one of"):
        dtw_distance(a, b, normalization="mean")


def test_known_small_case_by_hand():
    # 1-D: query 0,1,2 against 0,2: cells |0-0| + |1-0| (or |1-2|) + |2-2| = 1
    assert dtw_distance([0.0, 1.0, 2.0], [0.0, 2.0]) == pytest.approx(1.0)
    path, _ = warping_path([0.0, 1.0, 2.0], [0.0, 2.0])
    assert path.tolist() == [[0, 0], [1, 0], [2, 1]]  # ties: diagonal, then vertical


@pytest.mark.parametrize("seed", range(12))
def test_subsequence_equals_brute_force_over_all_excerpts(seed):
    rng = np.random.default_rng(seed)
    d = int(rng.integers(1, 4))
    q = rng.normal(size=(int(rng.integers(1, 8)), d))
    c = rng.normal(size=(int(rng.integers(1, 25)), d))
    start, end, cost = subsequence_dtw(q, c)
    best = min((naive(q, c[s : e + 1]), s, e) for s in range(len(c)) for e in range(s, len(c)))
    assert cost == pytest.approx(best[0], rel=1e-12)
    assert 0 <= start <= end < len(c)
    assert naive(q, c[start : end + 1]) == pytest.approx(cost, rel=1e-12)


def test_subsequence_finds_an_embedded_query():
    rng = np.random.default_rng(1)
    c = rng.normal(size=(200, 5))
    start, end, cost = subsequence_dtw(c[60:90], c)
    assert (start, end, cost) == (60, 89, 0.0)


@pytest.mark.parametrize("bad,match", [
    (np.zeros((0, 3)), "non-empty"),
    (np.zeros((4, 2)), "features per frame"),
    (np.array([[0.0, np.nan, 0.0]]), "NaN"),
])
def test_bad_inputs_are_refused_in_words(bad, match):
    with pytest.raises(ValueError, match=match):
        dtw_distance(np.zeros((3, 3)), bad)
    with pytest.raises(ValueError, match="band"):
        dtw_distance(np.zeros((3, 3)), np.zeros((3, 3)), band=-1)


def test_stale_kernel_caches_are_dropped_when_any_dtw_source_changes(tmp_path, monkeypatch):
    from app.core.dtw.codegen import cache as dtw_cache
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    (cache / "matrix.distance_matrix-1.py311.nbi").write_text("old")
    (cache / "matrix.distance_matrix-1.py311.1.nbc").write_text("old")
    (cache / "kernels.cpython-311.pyc").write_text("keep")  # not numba's: left alone
    monkeypatch.setattr(dtw_cache, "source_folders", lambda: [dtw_cache._SOURCES / "batch"])
    monkeypatch.setattr(dtw_cache, "cache_folder", lambda sources: cache)
    assert dtw_cache.drop_stale_caches() == 2  # no stamp yet: treated as stale
    assert sorted(p.name for p in cache.iterdir()) == ["dtw-sources.sha256", "kernels.cpython-311.pyc"]
    (cache / "lanes.x-1.py311.nbi").write_text("fresh")
    assert dtw_cache.drop_stale_caches() == 0  # same sources: the cache stays
    (cache / "dtw-sources.sha256").write_text("something else")
    assert dtw_cache.drop_stale_caches() == 1


def test_an_edit_drops_the_caches_of_the_modules_that_import_it_only(tmp_path, monkeypatch):
    import shutil

    from app.core.dtw.codegen import cache as dtw_cache
    sources = tmp_path / "dtw"
    shutil.copytree(dtw_cache._SOURCES, sources, ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    monkeypatch.setattr(dtw_cache, "_SOURCES", sources)
    # one cache folder per source folder, as numba keeps them
    monkeypatch.setattr(dtw_cache, "cache_folder", lambda folder: cache / folder.relative_to(sources))
    assert dtw_cache.drop_stale_caches() == 0  # empty folders: only the stamps are written
    assert len(list(cache.rglob("dtw-sources.sha256"))) == 6  # the package and its five subpackages
    cached = ["excerpt/scan.pruned_scan-120.py311.nbi", "excerpt/search.greedy-40.py311.1.nbc",
              "excerpt/spring.spring_push-9.py311.nbi", "pair/kernels.backtrack-200.py311.nbi",
              "batch/matrix._matrix_lanes-30.py311.2.nbc", "search/topk.rank-1.py311.nbi",
              "excerpt/removed_module.f-1.py311.nbi", "kernels.backtrack-200.py311.nbi"]  # last: before the move
    for name in cached:
        (cache / name).write_text("cached")
    with open(sources / "excerpt" / "scan.py", "a") as source:  # excerpt.search and spring import excerpt.scan
        source.write("\n# an edit\n")
    assert dtw_cache.drop_stale_caches() == 5
    assert sorted(p.relative_to(cache).as_posix() for p in cache.rglob("*.nb?")) == sorted(cached[3:6])
    assert dtw_cache.drop_stale_caches() == 0  # the stamps hold the edited sources now
    with open(sources / "pair" / "wavefront.py", "a") as source:  # kernels imports wave, which imports wavefront
        source.write("\n# an edit\n")
    assert dtw_cache.drop_stale_caches() == 3 and not list(cache.rglob("*.nb?"))


def test_the_cache_stamp_watches_the_folder_numba_caches_in_when_numba_was_imported_first(tmp_path):
    """pytest imports numba before app (its filterwarnings names a numba warning): the kernels must still be
    cached where the stamp looks, or an edit would leave a stale inlined kernel in place."""
    import subprocess
    import sys

    code = ("import numba, os; import app; from app.core.dtw.codegen import cache; "
            "folder = cache.cache_folder(cache.source_folders()[0]); "
            "print(numba.config.CACHE_DIR == os.environ['NUMBA_CACHE_DIR'], "
            "str(folder).startswith(os.environ['NUMBA_CACHE_DIR']))")
    env = {k: v for k, v in __import__("os").environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XMODAL_CACHE"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "True"]
