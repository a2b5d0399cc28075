"""Excerpt search: the k best non-overlapping excerpts of long documents for a query, exactly.

A candidate is every end frame ``e`` of every document with its slope-limited
subsequence DTW cost ``S[e]`` and the start of its optimal match, under an
:class:`~app.core.dtw.excerpt.rule.ExcerptRule` (the tempo range, default 1/3x
to 3x, and the cost, default per query frame; :mod:`app.core.dtw.excerpt.scan`).
``start`` and ``end`` are the path's first and last document frames.  The
answer is the greedy choice over all candidates in ascending
``(cost, document, end)``: a candidate is taken unless its frames
``[start, end]`` overlap an excerpt already taken from the same document or
come within fewer than ``rule.gap(n)`` frames (half the query) of one: those
are the same performance found again, one frame further on; the first ``k``
taken are the result.

:func:`brute_force_excerpts` computes every ``S[e]`` (the dense SIMD scan) and
makes that choice.  :func:`find_excerpts` gives the same excerpts with the same
costs, bit for bit: documents are scanned with the pruned scan under a
threshold ``tau`` that starts at a coarse search's bound
(:mod:`app.core.dtw.excerpt.seed`; infinity for small libraries) and, after each
document, drops to the k-th cost of the greedy choice over the candidates found
so far (or what other threads or shards found: ``exchange``).  Every end
with ``S[e] <= tau`` of a scanned document is found exactly; the greedy
decision for a candidate depends only on cheaper candidates of its own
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

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from app.core.dtw.excerpt.bound import block_boxes, query_boxes
from app.core.dtw.excerpt.clock import PHASES, PROFILE_SLOTS, cycle_rate
from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.scan import dense_scan, padded_transpose, pruned_scan, take_apart
from app.core.dtw.excerpt.tail import document_quarters
from app.core.dtw.pair.inputs import as_sequence, as_sequences


@dataclass(frozen=True)
class Excerpt:
    """One hit: frames ``start..end`` (inclusive) of document ``document``, DTW ``cost`` under the search's rule."""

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


def excerpt_frames(n: int, rule: ExcerptRule = ExcerptRule()) -> tuple[int, int]:
    """Shortest and longest excerpt, in document frames, that a query of ``n`` frames can match.

    Under the slope limit a path covers ``tempo`` query frames per document
    frame at the steepest (vertical run after diagonal) and ``tempo`` document
    frames per query frame at the flattest (horizontal run after diagonal, none
    in the first row).
    """
    return rule.frames(n)


def no_excerpt_reason(n: int, lengths, rule: ExcerptRule = ExcerptRule()) -> str:
    """Why a search found nothing: the one sentence a user needs (documents too short, or none)."""
    shortest, most = rule.frames(n)
    longest = max(lengths, default=0)
    if longest < shortest:
        return (f"no excerpt: a query of {n} frames matches {shortest} to {most} frames, and the longest "
                f"document has {longest}")
    return "no excerpt found"


@njit(cache=True)
def greedy(cand, count, k, taken, gap=0):
    """Indices of the greedy choice (see the module docstring) into ``taken`` (k,); returns how many."""
    costs = cand[:count, 0]
    order = np.argsort(cand[:count, 3], kind="mergesort")
    order = order[np.argsort(cand[order, 1], kind="mergesort")]
    order = order[np.argsort(costs[order], kind="mergesort")]
    return take_apart(cand, order, k, gap, taken)


def _choose(cand, count, k, gap) -> list[Excerpt]:
    """The greedy choice over ``cand[:count]``, looking only at the cheapest candidates it needs.

    The choice of a candidate depends only on those before it in ascending
    ``(cost, document, end)``, so greedy over every candidate with cost ``<= cut``
    gives the same first picks; ``cut`` grows until k are found.
    """
    costs = cand[:count, 0]
    size = 4096
    while True:
        if size < count:
            cut = np.partition(costs, size - 1)[size - 1]
            subset = np.ascontiguousarray(cand[:count][costs <= cut])
        else:
            cut, subset = np.inf, cand[:count]
        taken = np.empty(k, dtype=np.int64)
        got = greedy(subset, len(subset), k, taken, gap)
        if got == k or cut == np.inf:
            return [Excerpt(int(subset[t, 1]), int(subset[t, 2]), int(subset[t, 3]), float(subset[t, 0]))
                    for t in taken[:got]]
        size *= 8


class ExcerptDocuments:
    """Documents laid out for the scans once, for many queries.

    Each (m, d) document becomes a padded (d, stride) float64 copy, the min/max boxes (d, n_blocks) of its
    blocks of 8 frames (the coarse bound's envelope) and of its quarters of 4 (the fine bound's, float32:
    a quarter of the copy's size); about the documents' size again and a quarter more in memory.
    """

    def __init__(self, documents, d: int | None = None):
        docs = as_sequences(documents, np.float64, "documents", d)
        self.lengths = [len(doc) for doc in docs]
        self.dims = docs[0].shape[1] if docs else d
        self.transposed = [padded_transpose(doc) for doc in docs]
        self.boxes = [block_boxes(ct, m) for ct, m in zip(self.transposed, self.lengths)]
        self.quarters = [document_quarters(ct, m) for ct, m in zip(self.transposed, self.lengths)]

    def __len__(self) -> int:
        return len(self.lengths)

    @property
    def coarse(self):
        """The documents' coarse summaries (:class:`app.core.dtw.excerpt.seed.CoarseDocuments`), built on first use
        unless given (a library stores them at index time)."""
        if getattr(self, "_coarse", None) is None:
            from app.core.dtw.excerpt.seed import CoarseDocuments

            self._coarse = CoarseDocuments(self)
        return self._coarse

    @coarse.setter
    def coarse(self, value) -> None:
        self._coarse = value


def _prepare(query, documents):
    q = np.ascontiguousarray(as_sequence(query, np.float64, "query"))
    if not isinstance(documents, ExcerptDocuments):
        documents = ExcerptDocuments(documents, q.shape[1])
    elif documents.dims != q.shape[1]:
        raise ValueError(f"query has {q.shape[1]} dimensions, documents have {documents.dims}")
    return q, documents


def brute_force_excerpts(query, documents, k: int, rule: ExcerptRule = ExcerptRule()) -> list[Excerpt]:
    """The k best separate excerpts (see the module docstring) from the full subsequence DTW of every document."""
    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    q, docs = _prepare(query, documents)
    cand, count = np.empty((max(4096, sum(docs.lengths)), 4)), 0
    shortest = rule.frames(len(q))[0]
    for index, (ct, m) in enumerate(zip(docs.transposed, docs.lengths)):
        if m >= shortest:  # a shorter document holds no match
            count = dense_scan(q, ct, m, index, cand, count, rule.runs, rule.mode)
    return _choose(cand, count, k, rule.gap(len(q)))


#: Seed tau from the coarse summaries when the documents hold more than this many query lengths.
SEED_ABOVE = 64


def find_excerpts(query, documents, k: int, tau: float = np.inf, document_ids=None,
                  rule: ExcerptRule = ExcerptRule(), seed: bool | None = None, exchange=None,
                  order=None, profile: bool = False) -> tuple[list[Excerpt], ExcerptStats]:
    """The k best non-overlapping excerpts, as :func:`brute_force_excerpts`, with pruning.

    Parameters
    ----------
    query : array_like, (n, d)
    documents : sequence of array_like, each (m_i, d), or ExcerptDocuments
    k : int
    tau : float
        A known upper bound of the k-th cost (default: none).
    document_ids : sequence of int or None
        Numbers reported as ``Excerpt.document`` (default 0, 1, ...), for shards.
    rule : ExcerptRule
        Tempo range and cost (default: 1/3x to 3x, per query frame).
    seed : bool or None
        Start from the threshold of a coarse search (:func:`app.core.dtw.excerpt.seed.seed_tau`) and scan
        its documents first; None: when the documents hold more than :data:`SEED_ABOVE` query lengths.
        The hits are the same either way.
    exchange : callable or None
        ``exchange(costs, tau) -> tau`` after every document: ``costs`` are the current picks' costs (each a
        pick of the exact choice, see the module docstring), the returned threshold may be lowered by what
        other searches of disjoint documents found (threads, shards).
    order : iterable of int or None
        Positions of the documents in the order to scan them, taken one at a time (an iterator may hand
        them out as the scan goes: :class:`app.core.dtw.excerpt.threads.DocumentQueue`); default: the seed's,
        then as given.
    profile : bool
        Also split the time: ``stats.extra`` gets the seconds of the seed, the scans (and within them
        :data:`app.core.dtw.excerpt.clock.PHASES`, from the cycle counter) and the rest (the candidates'
        choice, exchange and compaction between documents, Python per document).  Same hits.

    Returns
    -------
    excerpts : list of Excerpt, cheapest first (at most k)
    stats : ExcerptStats
    """
    if k < 1:
        raise ValueError(f"k must be at least 1, not {k}")
    q, docs = _prepare(query, documents)
    n = len(q)
    ids = list(range(len(docs))) if document_ids is None else [int(x) for x in document_ids]
    eps = float(np.finfo(np.float64).eps)
    cand = np.empty((4096, 4))
    count = 0
    stats = np.zeros(PROFILE_SLOTS if profile else 3, dtype=np.int64)
    clock = time.perf_counter
    began = clock()
    taken = np.empty(k, dtype=np.int64)
    q_lo, q_hi = query_boxes(q)
    shortest = rule.frames(n)[0]
    gap = rule.gap(n)
    from app.core.dtw.excerpt.seed import scan_order, seeded_start

    start_tau, _, first = seeded_start(q, docs, k, rule, seed)
    seeded, scanned = clock() - began, 0.0
    tau = min(tau, start_tau)
    if order is None:
        order = scan_order(first, len(docs))
    picks, fresh, compacted = [], True, np.inf  # the greedy choice's costs so far; whether to choose again
    for index in order:
        ct, m, (lo, hi), doc_id = docs.transposed[index], docs.lengths[index], docs.boxes[index], ids[index]
        f_lo, f_hi = docs.quarters[index]
        if m < shortest:  # a shorter document holds no match
            continue
        slack = 1e-9 + 4 * (n + m) * eps
        if len(cand) < count + m:  # room for every end of the document: the scan never runs out
            cand = np.concatenate([cand[:count], np.empty((max(count + m, 2 * len(cand)) - count, 4))])
        bound, before = np.array([tau]), count
        scan_began = clock()
        count = pruned_scan(q, ct, m, lo, hi, f_lo, f_hi, q_lo, q_hi, doc_id, k, bound, slack, cand, count, stats,
                            rule.runs, rule.mode, gap)
        scanned += clock() - scan_began
        if count < 0:
            raise RuntimeError("excerpt candidate buffer overflow")  # cannot happen: one row per end at most
        # the candidates change only if the scan found ends or lowered tau (then it dropped some): most
        # documents of a long archive hold none, and choosing again would give the same picks
        fresh = fresh or count != before or bound[0] != tau
        tau = float(bound[0])
        if fresh:
            got = greedy(cand, count, k, taken, gap) if count else 0
            picks, fresh = [float(c) for c in cand[taken[:got], 0]], False
        if len(picks) == k:
            tau = min(tau, picks[-1])
        if exchange is not None:
            tau = min(tau, exchange([c for c in picks if c <= tau], tau))
        if (len(picks) == k or exchange is not None) and tau < compacted:  # nothing to drop if tau has not fallen
            keep = cand[:count, 0] <= tau * (1 + slack)
            kept = int(keep.sum())
            cand[:kept] = cand[:len(keep)][keep]
            fresh, count, compacted = fresh or kept < count, kept, tau
    keep = cand[:count, 0] <= tau
    chosen = _choose(np.ascontiguousarray(cand[:count][keep]), int(keep.sum()), k, gap)
    out = ExcerptStats(int(stats[0]), n * sum(docs.lengths), int(stats[1]) * 8, int(stats[2]), tau)
    if profile:
        rate = cycle_rate()
        out.extra = {"seed_s": seeded, "scan_s": scanned, "between_s": clock() - began - seeded - scanned,
                     **{f"{name}_s": stats[3 + p] / rate for p, name in enumerate(PHASES)}}
    return chosen, out


def merge_excerpts(parts, k: int) -> list[Excerpt]:
    """The k cheapest of shards' results (each the greedy choice of its own documents), ties as the greedy."""
    hits = [hit for part in parts for hit in part]
    return sorted(hits, key=lambda h: (h.cost, h.document, h.end))[:k]
