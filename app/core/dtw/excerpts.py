"""Excerpt search: the k best non-overlapping excerpts of long documents for a query, exactly.

A candidate is every end frame ``e`` of every document with its subsequence
DTW cost ``S[e]`` and the start of its optimal match
(:mod:`app.core.dtw.excerpt_scan`).  The answer is the greedy choice over all
candidates in ascending ``(cost, document, end)``: a candidate is taken unless
its frames ``[start, end]`` overlap an excerpt already taken from the same
document; the first ``k`` taken are the result.

:func:`brute_force_excerpts` computes every ``S[e]`` (the full DP, SIMD cell
costs) and makes that choice.  :func:`find_excerpts` gives the same excerpts
with the same costs, bit for bit: documents are scanned with the pruned DP
under a threshold ``tau`` that starts at infinity and, after each document,
drops to the k-th cost of the greedy choice over the candidates found so far.
Every end with ``S[e] <= tau`` of a scanned document is found exactly; the
greedy decision for a candidate depends only on cheaper candidates of its own
document, so restricted to costs ``<= tau_final`` the choice is the brute
force's (proof sketch in the tests' docstring).  Excerpts never cross
documents, so shards of documents can be searched apart and merged
(:func:`merge_excerpts`): the greedy choice over all is the cheapest ``k`` of
the shards' own choices.

Arithmetic is float64 throughout (a long path's sum in float32 would need a
slack that blunts the bounds).  Written here because no library searches
multivariate subsequence DTW exactly with pruning (UCR suite code is
univariate, fixed-length windows).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from app.core.dtw.excerpt_scan import last_row, pruned_scan
from app.core.dtw.inputs import as_sequence, as_sequences


@dataclass(frozen=True)
class Excerpt:
    """One hit: frames ``start..end`` (inclusive) of document ``document``, accumulated DTW ``cost``."""

    document: int
    start: int
    end: int
    cost: float


@dataclass
class ExcerptStats:
    """What the pruned search computed, against the ``n * total_frames`` cells of the brute force."""

    cells: int = 0
    cells_brute_force: int = 0
    columns: int = 0
    blocks_skipped: int = 0
    tau: float = float("inf")
    extra: dict = field(default_factory=dict)

    @property
    def cell_fraction(self) -> float:
        return self.cells / max(1, self.cells_brute_force)


@njit(cache=True)
def greedy(cand, count, k, taken):
    """Indices of the greedy choice (see the module docstring) into ``taken`` (k,); returns how many."""
    costs = cand[:count, 0]
    order = np.argsort(cand[:count, 3], kind="mergesort")
    order = order[np.argsort(cand[order, 1], kind="mergesort")]
    order = order[np.argsort(costs[order], kind="mergesort")]
    got = 0
    for idx in order:
        doc, start, end = cand[idx, 1], cand[idx, 2], cand[idx, 3]
        clash = False
        for t in range(got):
            other = taken[t]
            if cand[other, 1] == doc and cand[other, 2] <= end and start <= cand[other, 3]:
                clash = True
                break
        if not clash:
            taken[got] = idx
            got += 1
            if got == k:
                break
    return got


def _choose(cand, count, k) -> list[Excerpt]:
    taken = np.empty(k, dtype=np.int64)
    got = greedy(cand, count, k, taken)
    return [Excerpt(int(cand[t, 1]), int(cand[t, 2]), int(cand[t, 3]), float(cand[t, 0])) for t in taken[:got]]


def _prepare(query, documents):
    q = as_sequence(query, np.float64, "query")
    docs = as_sequences(documents, np.float64, "documents", q.shape[1])
    return q, docs


def brute_force_excerpts(query, documents, k: int) -> list[Excerpt]:
    """The k best non-overlapping excerpts from the full subsequence DTW of every document."""
    q, docs = _prepare(query, documents)
    rows = []
    for index, doc in enumerate(docs):
        cost, starts = last_row(q, np.ascontiguousarray(doc.T))
        rows.append(np.column_stack([cost, np.full(len(doc), index, float), starts, np.arange(len(doc))]))
    cand = np.ascontiguousarray(np.concatenate(rows))
    return _choose(cand, len(cand), k)


def find_excerpts(query, documents, k: int, block: int = 8,
                  tau: float = np.inf, document_ids=None) -> tuple[list[Excerpt], ExcerptStats]:
    """The k best non-overlapping excerpts, as :func:`brute_force_excerpts`, with pruning.

    Parameters
    ----------
    query : array_like, (n, d)
    documents : sequence of array_like, each (m_i, d)
    k : int
    block : int
        Document frames per block of the coarse lower-bound grid; changes the speed, never the result.
    tau : float
        A known upper bound of the k-th cost (default: none).
    document_ids : sequence of int or None
        Numbers reported as ``Excerpt.document`` (default 0, 1, ...), for shards.

    Returns
    -------
    excerpts : list of Excerpt, cheapest first (at most k)
    stats : ExcerptStats
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    q, docs = _prepare(query, documents)
    n = len(q)
    block = max(1, int(block))
    ids = list(range(len(docs))) if document_ids is None else [int(x) for x in document_ids]
    eps = float(np.finfo(np.float64).eps)
    cand = np.empty((4096, 4))
    count = 0
    stats = np.zeros(3, dtype=np.int64)
    taken = np.empty(k, dtype=np.int64)
    for doc, doc_id in zip(docs, ids):
        slack = 1e-9 + 4 * (n + len(doc)) * eps
        while True:
            got = pruned_scan(q, doc, doc_id, block, tau, slack, cand, count, stats)
            if got >= 0:
                count = got
                break
            cand = np.concatenate([cand, np.empty_like(cand)])
        if count and greedy(cand, count, k, taken) == k:
            tau = min(tau, float(cand[taken[k - 1], 0]))
            keep = cand[:count, 0] <= tau * (1 + slack)
            count = int(keep.sum())
            cand[:count] = cand[:len(keep)][keep]
    keep = cand[:count, 0] <= tau
    chosen = _choose(np.ascontiguousarray(cand[:count][keep]), int(keep.sum()), k)
    out = ExcerptStats(int(stats[0]), n * sum(len(x) for x in docs), int(stats[1]), int(stats[2]), tau)
    return chosen, out


def merge_excerpts(parts, k: int) -> list[Excerpt]:
    """The k cheapest of shards' results (each the greedy choice of its own documents), ties as the greedy."""
    hits = [hit for part in parts for hit in part]
    return sorted(hits, key=lambda h: (h.cost, h.document, h.end))[:k]
