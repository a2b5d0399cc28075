"""The excerpt search's lighter bookkeeping keeps every hit the brute force's, on the cases that stress it.

The pruned scan no longer resets the rows it did not compute (they hold inf
already) and finds the alive rows from both ends of the computed ones; it
looks for a lower tau only when new ends came; between documents the search
chooses and compacts only when the candidates or tau changed; the threads take
documents from one queue (:class:`app.core.dtw.excerpt.threads.DocumentQueue`).
Checked against the brute force where those shortcuts could go wrong: tempo-varied
copies of the query (bands of alive rows that split, die and come back), exact
ties (identical documents and a periodic one), k larger than the matches there are,
many documents that add no candidate (the search must not choose from stale
picks), and the profile (the same hits, its phases accounted).
"""

import numpy as np
import pytest

from app.core.dtw.excerpt.bound import block_boxes, query_boxes
from app.core.dtw.excerpt.clock import PHASES, PROFILE_SLOTS
from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.excerpt.scan import dense_scan, padded_transpose, pruned_scan
from app.core.dtw.excerpt.search import ExcerptDocuments, brute_force_excerpts, find_excerpts
from app.core.dtw.excerpt.seed import seed_tau
from app.core.dtw.excerpt.threads import DocumentQueue, find_excerpts_threaded
from app.core.dtw.excerpt.tail import document_quarters

RULES = [CLASSIC, ExcerptRule(), ExcerptRule(3, "normalized"), ExcerptRule(2, "per-frame")]
rules = pytest.mark.parametrize("rule", RULES, ids=lambda r: f"{r.tempo}x-{r.cost}")


def warped(rng, q, speed):
    """``q`` played at ``speed`` (linear interpolation), with a little noise."""
    t = np.linspace(0, len(q) - 1, max(4, int(round(len(q) / speed))))
    copy = np.stack([np.interp(t, np.arange(len(q)), q[:, c]) for c in range(q.shape[1])], axis=1)
    return copy + rng.normal(scale=0.05, size=copy.shape)


def tempo_varied(rng, d=5, documents=5):
    """Documents of noise and copies of the query at 0.35x-2.8x, some cut short; the query itself."""
    q = rng.normal(size=(int(rng.integers(24, 48)), d)).cumsum(0)
    docs = []
    for _ in range(documents):
        parts = []
        for _ in range(int(rng.integers(2, 6))):
            parts.append(rng.normal(size=(int(rng.integers(20, 300)), d)).cumsum(0) * 0.5 + q[0])
            copy = warped(rng, q, rng.uniform(0.35, 2.8))
            parts.append(copy[:int(len(copy) * rng.uniform(0.5, 1.0))] if rng.random() < 0.3 else copy)
        docs.append(np.concatenate(parts))
    return docs, q


@rules
@pytest.mark.parametrize("seed", range(10))
def test_tempo_varied_copies_single_threaded_and_threaded_give_the_brute_force(seed, rule):
    rng = np.random.default_rng(4000 + seed)
    docs, q = tempo_varied(rng)
    k = int(rng.integers(1, 12))
    want = brute_force_excerpts(q, docs, k, rule)
    prepared = ExcerptDocuments(docs)
    for seeded in (False, True):
        assert find_excerpts(q, prepared, k, rule=rule, seed=seeded)[0] == want
    assert find_excerpts_threaded(q, prepared, k, threads=int(rng.integers(2, 5)), rule=rule)[0] == want


@rules
@pytest.mark.parametrize("seed", range(6))
def test_the_scan_finds_exactly_the_ends_within_tau_where_alive_bands_split_and_return(seed, rule):
    # the rows' bookkeeping: a copy at a third of the tempo beside one at thrice it, and noise between,
    # so the alive rows start, split, die and come back; every end within tau must come out exactly
    rng = np.random.default_rng(4100 + seed)
    docs, q = tempo_varied(rng, d=int(rng.choice([3, 10, 15])), documents=1)
    y = docs[0]
    cand = np.empty((len(y) + 8, 4))
    count = dense_scan(np.ascontiguousarray(q), padded_transpose(y), len(y), 0, cand, 0, rule.runs, rule.mode)
    want = np.full(len(y), np.inf)
    want[cand[:count, 3].astype(int)] = cand[:count, 0]
    finite = want[np.isfinite(want)]
    for tau in np.quantile(finite, [0.001, 0.05, 0.4]):
        ct = padded_transpose(y)
        lo, hi = block_boxes(ct, len(y))
        q_lo, q_hi = query_boxes(np.ascontiguousarray(q))
        found = np.empty((len(y) + 8, 4))
        got = pruned_scan(np.ascontiguousarray(q), ct, len(y), lo, hi, *document_quarters(ct, len(y)), q_lo, q_hi, 0,
                          10 ** 9, np.array([tau]),
                          1e-9, found, 0, np.zeros(3, dtype=np.int64), rule.runs, rule.mode, rule.gap(len(q)))
        kept = found[:got][found[:got, 0] <= tau]
        assert np.array_equal(np.sort(kept[:, 3].astype(int)), np.flatnonzero(want <= tau))
        assert np.array_equal(kept[np.argsort(kept[:, 3]), 0], want[want <= tau])


@rules
@pytest.mark.parametrize("threads", [1, 2, 3, 7])
def test_exact_ties_identical_documents_and_a_periodic_one(rule, threads):
    # equal costs in several documents and at several ends: the order (cost, document, end) decides, on any
    # number of threads, whichever thread took which document
    rng = np.random.default_rng(4200 + threads)
    base = rng.normal(size=(400, 4)).cumsum(0)
    period = rng.normal(size=(60, 4)).cumsum(0)
    periodic = np.concatenate([period] * 8)
    docs = [base, base.copy(), periodic, base.copy(), rng.normal(size=(300, 4)).cumsum(0)]
    for q in (base[100:140].copy(), period[10:50].copy(), periodic[70:130].copy()):
        want = brute_force_excerpts(q, docs, 9, rule)
        assert len({h.cost for h in want}) < len(want)  # the ties are there
        prepared = ExcerptDocuments(docs)
        assert find_excerpts(q, prepared, 9, rule=rule)[0] == want
        assert find_excerpts_threaded(q, prepared, 9, threads=threads, rule=rule)[0] == want


@rules
def test_k_larger_than_the_matches_there_are(rule):
    rng = np.random.default_rng(4300)
    q = rng.normal(size=(30, 3)).cumsum(0)
    docs = [rng.normal(size=(int(m), 3)).cumsum(0) for m in (5, 9, 80, 120, 12)]  # two too short for any match
    want = brute_force_excerpts(q, docs, 500, rule)
    assert 0 < len(want) < 500
    prepared = ExcerptDocuments(docs)
    assert find_excerpts(q, prepared, 500, rule=rule)[0] == want
    assert find_excerpts(q, prepared, 500, rule=rule, seed=True)[0] == want
    assert find_excerpts_threaded(q, prepared, 500, threads=3, rule=rule)[0] == want


@rules
@pytest.mark.parametrize("seed", range(4))
def test_many_documents_without_candidates_between_ones_with_them(seed, rule):
    # after the first matches most documents add no candidate: the search keeps its picks instead of
    # choosing again; a later document with better matches must still replace them
    rng = np.random.default_rng(4400 + seed)
    q = rng.normal(size=(32, 4)).cumsum(0)
    docs = [rng.normal(size=(int(rng.integers(60, 200)), 4)).cumsum(0) * 3 for _ in range(40)]
    for at in (0, 17, 39):
        docs[at] = np.concatenate([docs[at], warped(rng, q, rng.uniform(0.6, 1.6)) * (1 + at / 100), docs[at]])
    for k in (1, 4, 10):
        want = brute_force_excerpts(q, docs, k, rule)
        prepared = ExcerptDocuments(docs)
        assert find_excerpts(q, prepared, k, rule=rule, seed=False)[0] == want
        assert find_excerpts(q, prepared, k, rule=rule, seed=False, order=range(39, -1, -1))[0] == want
        assert find_excerpts_threaded(q, prepared, k, threads=3, rule=rule)[0] == want


def test_the_queue_hands_each_document_to_one_thread_once():
    queue, counts = DocumentQueue([4, 2, 0, 1, 3]), [[0], [0]]
    first, second = queue.take(counts[0]), queue.take(counts[1])
    got = [next(first), next(second), next(second), next(first), next(first)]
    assert got == [4, 2, 0, 1, 3] and list(first) == [] and list(second) == [] and counts == [[3], [2]]


def test_the_profile_gives_the_same_hits_and_accounts_its_phases():
    rng = np.random.default_rng(4500)
    docs, q = tempo_varied(rng, documents=8)
    prepared = ExcerptDocuments(docs)
    plain, plain_stats = find_excerpts(q, prepared, 5)
    hits, stats = find_excerpts(q, prepared, 5, profile=True)
    assert hits == plain and stats.cells == plain_stats.cells
    x = stats.extra
    assert all(x[f"{p}_s"] >= 0 for p in PHASES) and x["kernel_s"] > 0 and len(PHASES) + 3 == PROFILE_SLOTS
    assert sum(x[f"{p}_s"] for p in PHASES) <= x["scan_s"] * 1.05 + 1e-3  # the phases lie within the scans
    hits, stats = find_excerpts_threaded(q, prepared, 5, threads=2, profile=True)
    assert hits == plain
    parts = stats.extra["threads"]
    assert sum(p["documents"] for p in parts) == len(docs) and sum(p["cells"] for p in parts) == stats.cells


@rules
@pytest.mark.parametrize("seed", range(4))
def test_the_seed_on_threads_is_the_seed_on_one(seed, rule):
    # the threaded search runs the seed's coarse search on its threads: the same threshold, costs and order
    rng = np.random.default_rng(4600 + seed)
    docs, q = tempo_varied(rng, documents=12)
    prepared = ExcerptDocuments(docs)
    k = int(rng.integers(1, 8))
    assert seed_tau(q, prepared, k, rule, threads=int(rng.integers(2, 4))) == seed_tau(q, prepared, k, rule)
    got, _ = find_excerpts_threaded(q, prepared, k, threads=2, rule=rule, seed=True)
    assert got == brute_force_excerpts(q, docs, k, rule)
