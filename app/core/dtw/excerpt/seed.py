"""A starting threshold for excerpt search from a coarse search: tau falls before the scan begins.

The pruned scan (:mod:`app.core.dtw.excerpt.scan`) prunes against ``tau``, an
upper bound of the final k-th cost; from infinity it computes most of its
cells before ``tau`` has fallen (10 h archive, measured: 6.6 M cells from none,
0.4 M with the final k-th cost known).  This module finds such a bound cheaply:

1. *Coarse summaries* (:class:`CoarseDocuments`, built once per library): each
   document as the means of its blocks of :data:`FACTOR` frames.
2. The query's block means are searched in them (the same excerpt search, 1/64
   of the cells of the brute force, itself pruned): the places most like the
   query.
3. Around each coarse hit, the exact query is scanned densely over a window of
   the real document (:func:`app.core.dtw.excerpt.scan.dense_scan`).  A window's
   cost for an end is the cost of a real path, so at least the end's cost in
   the whole document (floating-point addition is monotone, so the DP's value
   is the least of its paths' sums).
4. Of those ends, ones kept further apart than the longest match plus twice
   the merge gap (:func:`app.core.dtw.excerpt.scan.take_apart`): for each, the
   brute force's greedy takes it or a cheaper one that blocks it, and no pick
   blocks two, so its k-th cost is at most the k-th of them
   (:func:`app.core.dtw.excerpt.scan.separated_kth`'s argument, with upper
   bounds for costs).

The coarse search is a heuristic only: any place gives a valid bound, a good
one a low bound; the hits stay exact whatever it finds.
"""

from __future__ import annotations

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.scan import dense_scan, take_apart

#: Frames per coarse summary frame.
FACTOR = 8
#: Coarse hits per wanted hit (the coarse ranking is only roughly the fine one).
SPREAD = 2


def block_means(seq: np.ndarray, factor: int = FACTOR) -> np.ndarray:
    """``seq`` (m, d) as the means (ceil(m / factor), d) float64 of its blocks of ``factor`` frames."""
    m, d = seq.shape
    full = m // factor
    out = np.empty((-(-m // factor), d))
    out[:full] = np.asarray(seq[:full * factor], dtype=np.float64).reshape(full, factor, d).mean(axis=1)
    if full < len(out):
        out[full] = np.asarray(seq[full * factor:], dtype=np.float64).mean(axis=0)
    return out


class CoarseDocuments:
    """Block means of every document of an :class:`~app.core.dtw.excerpt.search.ExcerptDocuments`,
    laid out for the excerpt search (about 1/8 of the documents' memory)."""

    def __init__(self, documents, factor: int = FACTOR, means=None):
        from app.core.dtw.excerpt.search import ExcerptDocuments

        self.factor = factor
        if means is None:
            means = [block_means(ct[:, :m].T, factor) for ct, m in zip(documents.transposed, documents.lengths)]
        self.documents = ExcerptDocuments(means, documents.dims)


def _window(ct: np.ndarray, a: int, b: int) -> np.ndarray:
    """Frames ``[a, b)`` of a padded transposed document, padded again (a multiple of 8 columns)."""
    out = np.zeros((ct.shape[0], -(-(b - a) // 8) * 8))
    out[:, :b - a] = ct[:, a:b]
    return out


def seed_tau(query: np.ndarray, documents, k: int, rule: ExcerptRule = ExcerptRule(), threads: int = 1):
    """An upper bound of the k-th cost of the excerpt search, and the documents to scan first.

    Parameters
    ----------
    query : ndarray, (n, d) float64
    documents : ExcerptDocuments
        With :attr:`coarse` (built on first use).
    k : int
    rule : ExcerptRule
    threads : int
        Threads of the coarse search (:func:`app.core.dtw.excerpt.threads.find_excerpts_threaded`; the same
        hits): nearly all of the seed's time, which the threaded search would otherwise spend on one core.

    Returns
    -------
    tau : float
        ``inf`` when fewer than ``k`` separate ends were found.
    costs : list of float
        The costs of the separate ends (ascending); the k-th of any union of such lists over disjoint
        documents bounds the k-th cost of the search over their union.
    first : list of int
        Positions of the documents of the coarse hits, best first (a scan order that lets tau fall early).
    """
    from app.core.dtw.excerpt.search import find_excerpts

    coarse = documents.coarse
    f = coarse.factor
    n = len(query)
    if n < 2 * f:
        return np.inf, [], []
    cq = block_means(query, f)
    if threads > 1:
        from app.core.dtw.excerpt.threads import find_excerpts_threaded

        hits, _ = find_excerpts_threaded(cq, coarse.documents, SPREAD * k, threads, rule, seed=False)
    else:
        hits, _ = find_excerpts(cq, coarse.documents, SPREAD * k, rule=rule, seed=False)
    longest = rule.frames(n)[1]
    gap = rule.gap(n)
    windows: dict[int, list[list[int]]] = {}
    for hit in hits:  # the fine window: the coarse match, and room for the fine one's other tempo
        m = documents.lengths[hit.document]
        a = max(0, hit.start * f - n // 2 - f)
        b = min(m, (hit.end + 1) * f + n // 2 + f)
        spans = windows.setdefault(hit.document, [])
        for span in spans:
            if a <= span[1] and span[0] <= b:
                span[0], span[1] = min(a, span[0]), max(b, span[1])
                break
        else:
            spans.append([a, b])
    shortest = rule.frames(n)[0]
    rows = []
    for doc, spans in windows.items():
        for a, b in spans:
            if b - a < shortest:
                continue
            cand = np.empty((b - a + 8, 4))
            count = dense_scan(query, _window(documents.transposed[doc], a, b), b - a, doc, cand, 0, rule.runs,
                               rule.mode)
            cand = cand[:count]
            cand[:, 2:] += a
            rows.append(cand)
    first = list(dict.fromkeys(hit.document for hit in hits))
    if not rows:
        return np.inf, [], first
    cand = np.concatenate(rows)
    taken = np.empty(k, dtype=np.int64)
    got = take_apart(cand, np.argsort(cand[:, 0], kind="stable"), k, longest + 2 * gap + 2, taken)
    costs = sorted(float(c) for c in cand[taken[:got], 0])
    return (costs[k - 1] if got == k else np.inf), costs, first


def seeded_start(query: np.ndarray, documents, k: int, rule: ExcerptRule = ExcerptRule(),
                 seed: bool | None = None, threads: int = 1) -> tuple[float, list[float], list[int]]:
    """Where an excerpt search starts: :func:`seed_tau`'s threshold, costs and documents, or none of them.

    ``seed`` None: the coarse search runs only when the documents hold more than
    :data:`app.core.dtw.excerpt.search.SEED_ABOVE` query lengths (below that it costs more than it saves);
    True: always; False: never.  Returns ``(inf, [], [])`` when it does not run.  The one rule for the
    single process, its threads (``threads``: the coarse search's, :func:`seed_tau`) and the resident shards.
    """
    from app.core.dtw.excerpt.search import SEED_ABOVE

    if seed or (seed is None and sum(documents.lengths) > SEED_ABOVE * len(query)):
        return seed_tau(query, documents, k, rule, threads)
    return np.inf, [], []


def scan_order(first: list[int], count: int) -> list[int]:
    """The documents' positions ``0 .. count-1`` with ``first`` (the seed's documents) in front, the rest in order."""
    seen = set(first)
    return list(first) + [i for i in range(count) if i not in seen]
