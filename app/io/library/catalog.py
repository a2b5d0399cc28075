"""The SQLite catalog of a motion library: what each document is and where its features lie.

Tables
------
``meta``       key/value: ``schema``, ``rate`` (Hz of the feature store), ``generation``
               (which feature files are current).
``documents``  one row per indexed file: path (absolute), content hash, class label,
               actor, format, source rate and frames, frames at the library rate,
               share of frames that had gaps.
``segments``   per document and feature set, the rows ``[start, stop)`` of that
               document in the feature store of the current generation.
``failures``   files that could not be indexed in the last run that saw them, and why.
``stores``     per feature set, the checksum and fingerprint of its store file as written
               (:mod:`.integrity`); a library from before this table has none and reads as damaged
               until ``index`` records them.

The catalog and the feature files change together: new feature files are written
under a new generation number first, then one transaction points the catalog at
them, then the old files are deleted -- an interrupted run leaves the previous
library intact.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from .integrity import StoreRecord

SCHEMA_VERSION = "1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS documents (
    id INTEGER PRIMARY KEY,
    path TEXT UNIQUE NOT NULL,
    content_hash TEXT NOT NULL,
    label TEXT NOT NULL,
    actor TEXT NOT NULL,
    format TEXT NOT NULL,
    source_rate REAL NOT NULL,
    source_frames INTEGER NOT NULL,
    frames INTEGER NOT NULL,
    gap_fraction REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS segments (
    doc_id INTEGER NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
    feature_set TEXT NOT NULL,
    start INTEGER NOT NULL,
    stop INTEGER NOT NULL,
    PRIMARY KEY (doc_id, feature_set)
);
CREATE TABLE IF NOT EXISTS failures (path TEXT PRIMARY KEY, content_hash TEXT NOT NULL, problem TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS stores (
    feature_set TEXT PRIMARY KEY, generation INTEGER NOT NULL, digest TEXT NOT NULL,
    size INTEGER NOT NULL, mtime_ns INTEGER NOT NULL, ctime_ns INTEGER NOT NULL, inode INTEGER NOT NULL
);
"""

CATALOG_NAME = "catalog.sqlite"


class CatalogDamaged(Exception):
    """The catalog file is not a usable catalog (SQLite damage, missing tables, bad meta values)."""


def damaged(problem: str) -> str:
    """The one wording of every damaged-library message (so the user always learns the repair)."""
    return f"library damaged: {problem} \u2014 run xmodal index again"


@dataclass(frozen=True)
class DocumentRecord:
    """One document of the library (a row of ``documents``).

    ``frames`` counts frames at the library rate; ``source_rate`` (Hz) and
    ``source_frames`` describe the file as read.
    """

    path: str
    content_hash: str
    label: str
    actor: str
    format: str
    source_rate: float
    source_frames: int
    frames: int
    gap_fraction: float
    id: int | None = None

    @property
    def name(self) -> str:
        """The file (or trial folder) name."""
        return os.path.basename(self.path.rstrip("/" + os.sep))  # Path(...).name costs 20x more, per table cell


_DOC_COLUMNS = ("path", "content_hash", "label", "actor", "format", "source_rate", "source_frames", "frames",
                "gap_fraction")


class Catalog:
    """An open catalog (``LIB/catalog.sqlite``); use as a context manager.

    Parameters
    ----------
    folder : path
        The library folder (created if missing, unless ``reader``).
    reader : bool
        Open to read only: the schema is not created and nothing is written (no write lock is taken;
        SQLite still rolls back what a killed writer left in its journal).  The check is then
        :meth:`check` ``full=False``, and the reader must read every table it uses inside its own damage
        handling (:class:`~app.io.library.library.MotionLibrary` reads them all at once).

    Raises
    ------
    CatalogDamaged
        The file exists but is not a readable catalog.
    """

    def __init__(self, folder: str | Path, *, reader: bool = False):
        self.folder = Path(folder)
        if not reader:
            self.folder.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.folder / CATALOG_NAME)
        try:
            self._db.execute("PRAGMA foreign_keys = ON")
            if not reader:
                with self._db:
                    self._db.executescript(_SCHEMA)
                    self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
                    self._db.execute("INSERT OR IGNORE INTO meta VALUES ('generation', '0')")
            self.check(full=not reader)
        except (sqlite3.DatabaseError, CatalogDamaged, UnicodeDecodeError) as exc:  # bytes changed in text
            self._db.close()
            raise CatalogDamaged(f"{CATALOG_NAME} cannot be read ({str(exc)[:80]})") from None

    def check(self, full: bool = True) -> None:
        """Check the file and the meta values, so damage shows here and not in the middle of a query or
        a write: :class:`CatalogDamaged` or :class:`sqlite3.DatabaseError`.

        ``full`` (a writer, before it changes the file): SQLite's ``integrity_check`` (every page, and
        every index against its table: a damaged index was met only while writing) and every table read
        once.  Otherwise (a reader): ``quick_check``, the same page checks without comparing indexes
        with their tables (linear in the file's size instead of N log N; 2.5x faster on a catalog of
        10,000 documents).  That comparison is not needed to read: every read here scans the table
        itself, never an index (``NOT INDEXED``), so an index that disagrees with its table cannot
        mislead a reader, and a table SQLite cannot read fails inside the reader's damage handling.
        """
        pragma = "integrity_check" if full else "quick_check"
        status = self._db.execute(f"PRAGMA {pragma}").fetchone()
        if not status or status[0] != "ok":
            raise CatalogDamaged(f"integrity check failed: {str(status and status[0])[:60]}")
        if full:
            self.documents()
            for table in ("segments", "failures"):
                self._db.execute(f"SELECT * FROM {table}").fetchall()
        rate, generation = self.get("rate"), self.get("generation", "0")
        try:
            if rate is not None and not (0 < float(rate) < float("inf")):
                raise ValueError
        except ValueError:
            raise CatalogDamaged(f"the stored rate {rate[:20]!r} is not a positive number") from None
        if not generation.isdigit():
            raise CatalogDamaged(f"the stored generation {generation[:20]!r} is not a number")

    def close(self) -> None:
        self._db.close()

    @contextlib.contextmanager
    def snapshot(self) -> Iterator[None]:
        """Read the block in one transaction: every table as of the same commit (a reader's view)."""
        self._db.execute("BEGIN")
        try:
            yield
        finally:
            self._db.rollback()

    def __enter__(self) -> "Catalog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- meta ---------------------------------------------------------------------------------------------
    def get(self, key: str, default: str | None = None) -> str | None:
        row = self._db.execute("SELECT value FROM meta NOT INDEXED WHERE key = ?", (key,)).fetchone()
        return default if row is None else row[0]

    @property
    def rate(self) -> float | None:
        """Library rate in Hz, None for a library that was never written."""
        value = self.get("rate")
        return None if value is None else float(value)

    @property
    def generation(self) -> int:
        return int(self.get("generation", "0"))

    # -- documents ----------------------------------------------------------------------------------------
    def documents(self) -> list[DocumentRecord]:
        """Every document, in id order (the order of the feature store)."""
        rows = self._db.execute(f"SELECT {', '.join(_DOC_COLUMNS)}, id FROM documents NOT INDEXED ORDER BY id")
        return [DocumentRecord(*row) for row in rows]

    def segments(self, feature_set: str) -> dict[int, tuple[int, int]]:
        """Document id -> ``(start, stop)`` rows in the store of ``feature_set``."""
        rows = self._db.execute("SELECT doc_id, start, stop FROM segments NOT INDEXED WHERE feature_set = ?",
                                (feature_set,))
        return {doc: (start, stop) for doc, start, stop in rows}

    def feature_sets(self) -> list[str]:
        return [row[0] for row in self._db.execute("SELECT DISTINCT feature_set FROM segments ORDER BY 1")]

    def failures(self) -> dict[str, tuple[str, str]]:
        """Path -> ``(content_hash, problem)`` of files that could not be indexed."""
        return {p: (h, problem) for p, h, problem in self._db.execute("SELECT path, content_hash, problem "
                                                                       "FROM failures NOT INDEXED ORDER BY path")}

    def stores(self) -> dict[str, StoreRecord]:
        """Feature set -> the record of its store file (empty for a library made before the table)."""
        try:
            rows = self._db.execute("SELECT feature_set, generation, digest, size, mtime_ns, ctime_ns, inode "
                                    "FROM stores NOT INDEXED").fetchall()
        except sqlite3.OperationalError as exc:
            if "no such table" in str(exc):
                return {}
            raise
        return {row[0]: StoreRecord(*row) for row in rows}

    def _write_stores(self, stores: list[StoreRecord]) -> None:
        self._db.execute("DELETE FROM stores")
        self._db.executemany("INSERT INTO stores VALUES (?, ?, ?, ?, ?, ?, ?)",
                             [(r.feature_set, r.generation, r.digest, r.size, r.mtime_ns, r.ctime_ns, r.inode)
                              for r in stores])

    def commit_generation(self, rate: float, generation: int, documents: list[DocumentRecord],
                          segments: list[dict[str, tuple[int, int]]], failures: dict[str, tuple[str, str]],
                          forget_failures: list[str], stores: list[StoreRecord]) -> list[DocumentRecord]:
        """Replace the whole document table in one transaction.

        Parameters
        ----------
        rate : float
            Library rate, Hz.
        generation : int
            The feature files that hold ``segments``.
        documents : list of DocumentRecord
            In store order; ids are reassigned 1..N.
        segments : list of dict
            Per document, feature set -> ``(start, stop)``.
        failures : dict
            Path -> ``(hash, problem)`` to record.
        forget_failures : list of str
            Paths whose failure record is obsolete (indexed now, or gone).
        stores : list of StoreRecord
            The store files of ``generation`` (:func:`.integrity.record_store`).

        Returns
        -------
        The documents with their new ids.
        """
        out = []
        with self._db:
            self._db.execute("DELETE FROM segments")
            self._db.execute("DELETE FROM documents")
            for number, (doc, segs) in enumerate(zip(documents, segments), start=1):
                values = [getattr(doc, c) for c in _DOC_COLUMNS]
                self._db.execute(f"INSERT INTO documents ({', '.join(_DOC_COLUMNS)}, id) "
                                 f"VALUES ({', '.join('?' * (len(_DOC_COLUMNS) + 1))})", values + [number])
                self._db.executemany("INSERT INTO segments VALUES (?, ?, ?, ?)",
                                     [(number, fs, int(a), int(b)) for fs, (a, b) in segs.items()])
                out.append(DocumentRecord(*values, id=number))
            self._db.executemany("DELETE FROM failures WHERE path = ?", [(p,) for p in forget_failures])
            self._db.executemany("INSERT OR REPLACE INTO failures VALUES (?, ?, ?)",
                                 [(p, h, problem) for p, (h, problem) in failures.items()])
            self._db.execute("INSERT OR REPLACE INTO meta VALUES ('rate', ?)", (repr(float(rate)),))
            self._db.execute("INSERT OR REPLACE INTO meta VALUES ('generation', ?)", (str(generation),))
            self._write_stores(stores)
        return out
