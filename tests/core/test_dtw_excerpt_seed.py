"""Seeded and threaded excerpt search: the same hits as the brute force, whatever tau they start from.

The seed (:func:`app.core.dtw.excerpt.seed.seed_tau`) is the k-th cost of ends
kept apart that were scanned exactly in windows around a coarse search's hits;
a window's cost is a real path's, so at least the end's cost, and the separated
ends bound the brute force's k-th cost.  The threaded search shares its picks
between threads (:class:`app.core.dtw.excerpt.threads.PickPool`).  Both are
checked against the brute force on random walks with embedded, tempo-changed
copies of the query (so the coarse search finds real matches and tau starts
low) and on walks without (so it starts from whatever the coarse search found).
"""

import numpy as np
import pytest

from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts
from app.core.dtw.excerpt.seed import CoarseDocuments, block_means, seed_tau
from app.core.dtw.excerpt.threads import find_excerpts_threaded

RULES = [CLASSIC, ExcerptRule(), ExcerptRule(3, "normalized"), ExcerptRule(2, "per-frame")]
rules = pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.tempo}x-{r.cost}")


def archive(rng, embed: bool, d: int = 4):
    """Random-walk documents and a query; with ``embed``, warped noisy copies of the query in some documents."""
    docs = [rng.normal(size=(int(m), d)).cumsum(0) for m in rng.integers(300, 2500, int(rng.integers(3, 9)))]
    q = rng.normal(size=(int(rng.integers(16, 60)), d)).cumsum(0)
    if embed:
        for doc in rng.choice(len(docs), size=min(3, len(docs)), replace=False):
            speed = rng.uniform(0.7, 1.4)
            t = np.linspace(0, len(q) - 1, max(8, int(len(q) / speed)))
            copy = np.stack([np.interp(t, np.arange(len(q)), q[:, c]) for c in range(d)], axis=1)
            at = int(rng.integers(0, len(docs[doc]) - len(copy)))
            docs[doc][at:at + len(copy)] = copy + docs[doc][at] - copy[0] + rng.normal(scale=0.1, size=copy.shape)
    return docs, q


@rules
@pytest.mark.parametrize("seed", range(16))
def test_the_seed_bounds_the_kth_cost_and_the_seeded_search_is_the_brute_force(seed, rule):
    rng = np.random.default_rng(700 + seed)
    docs, q = archive(rng, embed=seed % 2 == 0)
    k = int(rng.integers(1, 7))
    want = brute_force_excerpts(q, docs, k, rule)
    prepared = ExcerptDocuments(docs)
    tau, costs, first = seed_tau(q, prepared, k, rule)
    if len(want) == k:
        assert tau >= want[-1].cost
    assert costs == sorted(costs) and set(first) <= set(range(len(docs)))
    got, _ = find_excerpts(q, prepared, k, rule=rule, seed=True)
    assert got == want


def test_an_embedded_copy_seeds_tau_near_the_final_kth_cost():
    # the seed is meant to start the scan close to the end: with the query's copies in the documents
    # the coarse search finds them and the seeded scan computes fewer cells than one from infinity
    rng = np.random.default_rng(5)
    docs, q = archive(rng, embed=True)
    while len(docs) < 8:
        docs, q = archive(rng, embed=True)
    prepared = ExcerptDocuments(docs)
    want = brute_force_excerpts(q, prepared, 3)
    tau, _, _ = seed_tau(q, prepared, 3)
    assert want[-1].cost <= tau < np.inf
    seeded = find_excerpts(q, prepared, 3, seed=True)
    unseeded = find_excerpts(q, prepared, 3, seed=False)
    assert seeded[0] == unseeded[0] == want
    assert seeded[1].cells <= unseeded[1].cells


@rules
@pytest.mark.parametrize("seed", range(12))
def test_threads_sharing_their_picks_give_the_brute_force(seed, rule):
    rng = np.random.default_rng(900 + seed)
    docs, q = archive(rng, embed=seed % 3 != 0)
    k = int(rng.integers(1, 8))
    want = brute_force_excerpts(q, docs, k, rule)
    got, stats = find_excerpts_threaded(q, ExcerptDocuments(docs), k, threads=int(rng.integers(2, 4)), rule=rule)
    assert got == want
    assert stats.cells <= stats.cells_brute_force + 8 * len(q) * len(docs)


def test_block_means_and_given_coarse_summaries():
    y = np.arange(20.0)[:, None] * np.ones((1, 3))
    means = block_means(y, 8)
    assert np.allclose(means[:, 0], [3.5, 11.5, 17.5])
    prepared = ExcerptDocuments([y, 2 * y])
    stored = CoarseDocuments(prepared, means=[block_means(y), block_means(2 * y)])
    prepared.coarse = stored
    assert prepared.coarse is stored and stored.documents.lengths == [3, 3]
