"""Excerpt search in a motion library: where in its (long) documents a query motion happens."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.dtw.excerpt.rule import ExcerptRule
from app.core.dtw.excerpt.search import Excerpt, ExcerptStats, find_excerpts

from .library import FeatureCollection


@dataclass(frozen=True)
class ExcerptHit:
    """An excerpt of a library document, in seconds at the library rate.

    ``start_s`` is the time of the first matched frame, ``end_s`` the time just
    after the last one (``(end + 1) / rate``), so ``end_s - start_s`` is the duration.
    ``rule`` is the search's (its tempo range and cost).
    """

    record: object  # DocumentRecord
    excerpt: Excerpt
    rate: float
    rule: ExcerptRule = ExcerptRule()

    @property
    def start_s(self) -> float:
        return self.excerpt.start / self.rate

    @property
    def end_s(self) -> float:
        return (self.excerpt.end + 1) / self.rate

    @property
    def cost(self) -> float:
        return self.excerpt.cost


def search_excerpts(collection: FeatureCollection, query, k: int = 10, client=None, documents=None,
                    rule: ExcerptRule = ExcerptRule(), shards=None, progress=None,
                    should_stop=None) -> tuple[list[ExcerptHit], ExcerptStats | None]:
    """The k best separate excerpts of the collection's documents for ``query`` (T, d) at its rate, under ``rule``.

    With ``shards`` (a :class:`app.io.cluster.shards.ResidentLibrary` of the same
    library and feature set) the search runs on the workers that keep the
    documents; with a dask ``client`` the documents are sent to its workers in
    shards for this query.  The same hits either way; no statistics come back then.
    ``documents``: the collection's documents with fewer columns, (m, d) arrays in
    the same order (a query comparing a subset of the sensors); default: the
    collection's own (not with ``shards``, which hold every column).  ``progress(done, total)`` (shards
    answered) and ``should_stop()`` go to :meth:`~app.io.cluster.shards.ResidentLibrary.excerpts`.
    """
    if shards is not None:
        if documents is not None:
            raise ValueError("resident shards hold every sensor's columns; search a subset without them")
        hits, stats = shards.excerpts(query, k, rule=rule, progress=progress, should_stop=should_stop), None
    elif client is not None:
        from app.io.cluster.excerpts import distributed_excerpts
        shipped = collection.sequences if documents is None else documents
        hits, stats = distributed_excerpts(client, query, shipped, k, rule=rule), None
    else:
        scanned = collection.excerpt_documents if documents is None else documents
        hits, stats = find_excerpts(np.asarray(query, dtype=np.float64), scanned, k, rule=rule)
    return [ExcerptHit(collection.records[h.document], h, collection.rate, rule) for h in hits], stats
