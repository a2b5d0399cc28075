"""What ``index`` checks before it writes, and how it repairs a damaged library: by rebuilding it.

:func:`library_problem` runs every check a reader runs (:mod:`.consistency`: the catalog's fields,
the segments against the stores) and, beyond them, hashes every store in full against the digest the
catalog recorded (:mod:`.integrity`; a reader hashes only when a store's fingerprint changed).  So
whatever ``query`` refuses as damage, ``index`` finds too, and :func:`repair_if_damaged` sets the
damaged files aside and lets the run rebuild the library from its sources.
"""

from __future__ import annotations

import os
import sqlite3
import time
from pathlib import Path

from app.core.features.sets import FEATURE_SETS
from app.io.write_faults import fault_message

from .catalog import CATALOG_NAME, Catalog, CatalogDamaged
from .consistency import catalog_problem, store_problem
from .integrity import StoreRecord, record_store, store_mismatch
from .store import feature_file, open_feature_file


def library_problem(library: Path) -> tuple[str | None, list[StoreRecord]]:
    """What is wrong with the library (None when nothing), and the records of its stores as they are now:
    the checksums of a library written before the catalog had them, the new fingerprint of a store whose
    content is unchanged.  Nothing is written here: the index run records them when it commits, so a run
    that fails (a full disk) leaves the catalog as it was."""
    with Catalog(library) as catalog:
        generation, documents = catalog.generation, catalog.documents()
        segments = {fs: catalog.segments(fs) for fs in FEATURE_SETS}
        problem = catalog_problem(catalog.rate, documents, segments)
        if problem:
            return problem, []
        recorded = catalog.stores()
        checked = []
        for fs in catalog.feature_sets():
            path = feature_file(library, fs, generation)
            problem = store_problem(fs, open_feature_file(library, fs, generation), documents, segments[fs])
            if problem:
                return problem, []
            record = recorded.get(fs)
            if record is None:  # an older library (no checksums yet): its stores passed every other check
                checked.append(record_store(path, fs, generation))
                continue
            problem = store_mismatch(path, record, generation, full=True)
            if problem:
                return problem, []
            checked.append(record_store(path, fs, generation, record.digest))
    return None, checked


def repair_if_damaged(library: Path) -> tuple[str, list[StoreRecord]]:
    """Move a damaged catalog (and its feature files) aside so this run rebuilds the library from its
    sources; returns what was wrong ("" for a sound library) and the checked store records (see
    :func:`library_problem`).  The damaged files are kept, renamed ``*.damaged``, never deleted: they
    may still be worth a look."""
    try:
        problem, checked = library_problem(library) if (library / CATALOG_NAME).exists() else (None, [])
        if problem is None:
            return "", checked
    except (CatalogDamaged, sqlite3.DatabaseError, OSError, ValueError) as exc:
        if fault_message(exc) is not None:
            raise  # a full or read-only disk under a sound library: the user's to fix, never "damage"
        problem = str(exc)
    set_aside(library)
    return problem, []


def set_aside(library: Path) -> None:
    """Rename the catalog and the feature files ``*.<time>.damaged`` (``features`` itself when it is not a
    folder: a file or a link there would stop the rebuild)."""
    stamp = time.strftime("%Y%m%dT%H%M%S")
    features = library / "features"
    stores = sorted(features.glob("*.npy")) if features.is_dir() and not features.is_symlink() else [features]
    for path in [library / CATALOG_NAME, *stores]:
        if os.path.lexists(path):
            os.replace(path, path.with_name(f"{path.name}.{stamp}.damaged"))
