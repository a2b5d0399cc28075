"""Excerpt search: the pruned scan gives the brute force's excerpts, costs bit for bit.

Why the pruned result is exact: a cell is kept while its cost so far plus a
lower bound of what the rest of any path must pay stays within ``tau``, so
every cell of an optimal match with ``S[e] <= tau`` is kept with its exact
value; ``tau`` only falls (the k-th greedy cost after each document), so every
end with ``S[e] <= tau_final`` is found; and the greedy choice up to
``tau_final`` only looks at cheaper candidates.  These tests check it against
the brute force and the plain reference on random walks and real HDM05
features, and that shards merge to the same hits.
"""

import numpy as np
import pytest

from app.core.dtw import reference
from app.core.dtw.excerpts import brute_force_excerpts, find_excerpts, merge_excerpts


def walks(rng, lengths, d):
    return [rng.normal(size=(int(m), d)).cumsum(0) for m in lengths]


@pytest.mark.parametrize("seed", range(30))
def test_pruned_equals_brute_force_on_random_walks(seed):
    rng = np.random.default_rng(seed)
    d = int(rng.integers(1, 6))
    docs = walks(rng, rng.integers(1, 120, int(rng.integers(1, 6))), d)
    q = rng.normal(size=(int(rng.integers(1, 15)), d)).cumsum(0)
    k = int(rng.integers(1, 8))
    want = brute_force_excerpts(q, docs, k)
    got, stats = find_excerpts(q, docs, k, block=int(rng.integers(1, 12)))
    assert got == want
    for hit in want:  # and the brute force is the plain reference's subsequence DTW
        assert reference.subsequence_row(q, docs[hit.document])[hit.end] == hit.cost
        assert reference.subsequence_match(q, docs[hit.document], hit.end)[0] == hit.start
    assert stats.cells <= stats.cells_brute_force + sum(len(x) for x in docs)


@pytest.mark.parametrize("seed", range(6))
def test_pruning_from_the_first_document_with_the_exact_kth_cost(seed):
    # tau = the brute force's k-th cost from the start: every document is scanned under the tightest
    # threshold allowed, so the bounds prune as hard as they ever can, and the hits must still be identical
    rng = np.random.default_rng(100 + seed)
    d = int(rng.integers(2, 8))
    docs = walks(rng, rng.integers(200, 700, 4), d)
    q = docs[1][100:140] + rng.normal(scale=0.3, size=(40, d))
    k = int(rng.integers(2, 9))
    want = brute_force_excerpts(q, docs, k)
    got, stats = find_excerpts(q, docs, k, block=int(rng.integers(2, 12)), tau=want[-1].cost)
    assert got == want
    assert stats.cells < stats.cells_brute_force // 2


def test_hits_do_not_overlap_and_an_embedded_copy_is_found_first():
    rng = np.random.default_rng(4)
    docs = walks(rng, [400, 300], 10)
    q = docs[1][120:180] + rng.normal(scale=1e-3, size=(60, 10))
    hits, stats = find_excerpts(q, docs, 5)
    assert (hits[0].document, hits[0].start, hits[0].end) == (1, 120, 179)
    for a in hits:
        for b in hits:
            if a is not b and a.document == b.document:
                assert a.end < b.start or b.end < a.start
    assert [h.cost for h in hits] == sorted(h.cost for h in hits)


def test_fewer_documents_frames_than_k_gives_what_exists():
    q = np.zeros((3, 2))
    hits, _ = find_excerpts(q, [np.ones((2, 2))], 10)
    assert hits == brute_force_excerpts(q, [np.ones((2, 2))], 10) and len(hits) == 1


def test_shards_merge_to_the_same_hits():
    rng = np.random.default_rng(9)
    docs = walks(rng, rng.integers(50, 200, 9), 4)
    q = docs[5][30:60].copy()
    want = brute_force_excerpts(q, docs, 6)
    parts = [find_excerpts(q, docs[i:i + 3], 6, document_ids=range(i, i + 3))[0] for i in (0, 3, 6)]
    assert merge_excerpts(parts, 6) == want


@pytest.mark.data
def test_real_hdm05_take_pruned_equals_brute_force(shared_data):
    from app.io.library.extract import file_features
    take = shared_data / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d"
    other = shared_data / "hdm05" / "c3d" / "HDM_mm_01-02_03_120.c3d"
    seqs = [file_features(path, ("a",), 30.0).sequences["a"].astype(np.float64) for path in (take, other)]
    q = seqs[0][400:520]  # 4 s of the bd take
    want = brute_force_excerpts(q, seqs, 10)
    got, stats = find_excerpts(q, seqs, 10)
    assert got == want and (got[0].document, got[0].start, got[0].end, got[0].cost) == (0, 400, 519, 0.0)
    assert stats.cells < stats.cells_brute_force  # the bounds prune on real motion
