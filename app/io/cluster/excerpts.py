"""Excerpt search over a dask cluster: documents in shards, one exact search per shard, merged.

Excerpts never cross documents, so each shard's greedy choice is the global
choice restricted to its documents, and the global k best are the cheapest k
of the shards' results (:func:`app.core.dtw.excerpt.search.merge_excerpts`): the
hits are the single-process hits.  Shards are contiguous runs of documents
balanced by frames, a few per worker so a slow shard does not hold the rest.
"""

from __future__ import annotations

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import find_excerpts, merge_excerpts


def shards_by_frames(lengths, parts: int) -> list[range]:
    """Contiguous document ranges of about equal total frames (at most ``parts``, none empty)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    cuts = np.searchsorted(np.cumsum(lengths), np.linspace(0, lengths.sum(), max(1, parts) + 1)[1:-1], "right")
    bounds = np.unique(np.concatenate([[0], cuts, [len(lengths)]]))
    return [range(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _search_shard(query, documents, ids, k, rule):
    return find_excerpts(query, documents, k, document_ids=ids, rule=rule)[0]


def distributed_excerpts(client, query, documents, k: int, shards_per_worker: int = 2,
                         rule: ExcerptRule = ExcerptRule()):
    """:func:`app.core.dtw.excerpt.search.find_excerpts` of ``query`` over ``documents``, sharded on ``client``."""
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    query = np.array(query, dtype=np.float64)
    futures = []
    for shard in shards_by_frames([len(d) for d in documents], shards_per_worker * workers):
        part = [np.array(documents[i], dtype=np.float64) for i in shard]  # plain arrays: memory maps do not travel
        # scattered, not embedded in the task: a task carrying megabytes makes dask warn and resend it
        futures.append(client.submit(_search_shard, query, client.scatter(part, hash=False), list(shard), k, rule,
                                     pure=False))
    return merge_excerpts(client.gather(futures), k)
