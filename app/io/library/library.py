"""Reading a motion library: its documents and their feature sequences."""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from app.core.dtw import DtwLibrary
from app.core.dtw.excerpt.search import ExcerptDocuments
from app.core.features.sets import FEATURE_SETS
from app.io.errors import MotionFileError

from .catalog import CATALOG_NAME, Catalog, CatalogDamaged, DocumentRecord, damaged
from .consistency import catalog_problem, store_problem
from .integrity import store_mismatch
from .store import feature_file, open_coarse, open_feature_file


def is_library(path: str | Path) -> bool:
    """Whether ``path`` is a library folder (it holds a catalog)."""
    return (Path(path) / CATALOG_NAME).is_file()


@dataclass(frozen=True, eq=False)
class FeatureCollection:
    """The documents of a library that have one feature set.

    Attributes
    ----------
    feature_set : str
    records : list of DocumentRecord
    sequences : list of ndarray
        (T_k, d) float32 read-only views into the memory-mapped store.
    rate : float
        Hz.
    store_rows : (ndarray, ndarray) or None
        ``(flat, offsets)``: the store rows holding the sequences back to back,
        document ``k`` at ``flat[offsets[k]:offsets[k + 1]]``, when they are adjacent.
    folder : Path or None
        The library folder it was read from (resident shards open it again on the workers).
    generation : int or None
        The store generation the sequences were read from.
    rows : (ndarray) or None
        (n, 2) int64: each document's ``(start, stop)`` rows in the store.
    """

    feature_set: str
    records: list
    sequences: list
    rate: float
    store_rows: tuple | None = field(default=None, repr=False)
    folder: Path | None = field(default=None, repr=False)
    generation: int | None = field(default=None, repr=False)
    rows: np.ndarray | None = field(default=None, repr=False)

    @property
    def labels(self) -> np.ndarray:
        return np.array([r.label for r in self.records])

    def __len__(self) -> int:
        return len(self.records)

    @cached_property
    def dtw_library(self) -> DtwLibrary:
        """The sequences prepared once for DTW queries (:class:`app.core.dtw.DtwLibrary`, float32).

        Built on first use; when the documents are adjacent rows of the store
        (as the indexer writes them) it wraps the memory-mapped rows without a copy.
        """
        if not self.sequences:
            raise ValueError(f"no document has the {self.feature_set} features")
        if self.store_rows is not None:
            return DtwLibrary.from_flat(*self.store_rows, dtype=np.float32)
        return DtwLibrary(self.sequences, np.float32)

    @cached_property
    def coarse(self) -> list | None:
        """Per document its coarse summary (block means, written at index time:
        :func:`app.io.library.store.write_coarse`), memory-mapped; None for a library indexed before them."""
        if self.folder is None or self.rows is None:
            return None
        return open_coarse(self.folder, self.feature_set, self.generation, self.rows)

    @cached_property
    def excerpt_documents(self) -> ExcerptDocuments:
        """The sequences laid out once for excerpt search (:class:`app.core.dtw.excerpt.search.ExcerptDocuments`)."""
        if not self.sequences:
            raise ValueError(f"no document has the {self.feature_set} features")
        documents = ExcerptDocuments(self.sequences)
        if self.coarse is not None:
            from app.core.dtw.excerpt.seed import CoarseDocuments

            documents.coarse = CoarseDocuments(documents, means=self.coarse)
        return documents


class MotionLibrary:
    """A library folder made by :func:`app.io.library.indexer.index_folder`.

    Parameters
    ----------
    folder : path

    Raises
    ------
    MotionFileError
        ``folder`` is not a library, or its store is damaged.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        if not is_library(self.folder):
            raise MotionFileError(self.folder, "is not a motion library (no catalog.sqlite); "
                                               "make one with: xmodal index DIR --out LIB")
        self._read_catalog()

    def _read_catalog(self) -> None:
        try:
            # every table is read here, once, so damage the reader's quick check leaves to the reads
            # shows now, inside this handler, and not in the middle of a query; in one read transaction,
            # so an index run committing meanwhile never gives documents of one generation and
            # segments of the next
            with Catalog(self.folder, reader=True) as catalog, catalog.snapshot():
                self.rate = catalog.rate
                self.generation = catalog.generation
                self.documents: list[DocumentRecord] = catalog.documents()
                self._segments = {fs: catalog.segments(fs) for fs in FEATURE_SETS}
                self.failures = catalog.failures()
                self._stores = catalog.stores()
        except (CatalogDamaged, sqlite3.DatabaseError, ValueError) as exc:  # ValueError: undecodable text
            raise MotionFileError(self.folder, damaged(str(exc))) from None
        if self.rate is None:
            raise MotionFileError(self.folder, "the library was never completely written; index it again")
        problem = catalog_problem(self.rate, self.documents, self._segments)
        if problem:
            raise MotionFileError(self.folder, damaged(problem))

    def features(self, feature_set: str) -> FeatureCollection:
        """The documents with ``feature_set`` and their sequences (memory-mapped)."""
        if feature_set not in FEATURE_SETS:
            raise ValueError(f"unknown feature set {feature_set!r}; choose one of {sorted(FEATURE_SETS)}")
        segments = self._segments[feature_set]
        records = [d for d in self.documents if d.id in segments]
        if not records:
            return FeatureCollection(feature_set, [], [], self.rate, folder=self.folder)
        try:
            # a plain ndarray over the mapped pages: a slice of a np.memmap costs 15x more (3 us against
            # 0.2 us, its __array_finalize__), 0.1 s for the 30,000 slices of a library of 10,000 documents
            store = open_feature_file(self.folder, feature_set, self.generation).view(np.ndarray)
            problem = store_mismatch(feature_file(self.folder, feature_set, self.generation),
                                     self._stores.get(feature_set), self.generation, full=False)
        except (OSError, ValueError) as exc:  # missing, or not a store: damage, unless an index run replaced it
            problem = str(exc)
        # what index would repair (the store's checksum, then the catalog's rows against the store)
        problem = problem or store_problem(feature_set, store, self.documents, segments)
        if problem:
            # an index run may have committed a new generation (and removed or replaced this one) since
            # the catalog was read: read it again, once, instead of calling a library in the middle of an
            # update damaged
            generation = self.generation
            self._read_catalog()
            if self.generation == generation:
                raise MotionFileError(self.folder, damaged(problem))
            return self.features(feature_set)
        sequences = [store[segments[d.id][0]:segments[d.id][1]] for d in records]
        rows = np.array([segments[d.id] for d in records], dtype=np.int64)
        adjacent = bool(np.all(rows[1:, 0] == rows[:-1, 1]))
        store_rows = None
        if adjacent:  # the usual layout: the DTW library can wrap the mapped rows as they are
            store_rows = (store[rows[0, 0]:rows[-1, 1]], np.append(rows[:, 0], rows[-1, 1]) - rows[0, 0])
        return FeatureCollection(feature_set, records, sequences, self.rate, store_rows, self.folder,
                                 self.generation, rows)
