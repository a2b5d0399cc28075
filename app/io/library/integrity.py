"""A checksum per feature store, so a store that is not the one the catalog describes is caught.

The consistency checks (:mod:`.consistency`) see a store of the wrong width or length, but not one of
the right shape and other content: an ``ahat`` store copied over the ``ghat`` one (both 10 columns,
as many rows) was read as ``ghat``.  Each store is therefore recorded in the catalog when it is
written (``stores`` table): its BLAKE2b digest, and its size, modification and change times (ns) and
inode number (its *fingerprint*).

Hashing a store costs a read of the whole file, too slow for every query of a large library, so the
readers compare the fingerprint (one ``stat``) and hash only when it differs: a copy, a ``mv``, an edit
or a restore from a backup changes at least one of the four (the change time cannot be set back from
user space).  ``index`` hashes every store in full on every run and rebuilds when a digest differs,
and records the new fingerprint of a store whose content is unchanged (after a ``chmod``, say).
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

_CHUNK = 1 << 20


@dataclass(frozen=True)
class StoreRecord:
    """What the catalog knows of one store file: its digest and its fingerprint at write time."""

    feature_set: str
    generation: int
    digest: str
    size: int
    mtime_ns: int
    ctime_ns: int
    inode: int

    def fingerprint(self) -> tuple[int, int, int, int]:
        return self.size, self.mtime_ns, self.ctime_ns, self.inode


def fingerprint(path: str | Path) -> tuple[int, int, int, int]:
    """``(size, mtime_ns, ctime_ns, inode)`` of ``path`` (one ``stat``)."""
    info = os.stat(path)
    return info.st_size, info.st_mtime_ns, info.st_ctime_ns, info.st_ino


def digest(path: str | Path) -> str:
    """BLAKE2b (32 bytes, hex) of the whole file, read in 1 MB chunks."""
    hasher = hashlib.blake2b(digest_size=32)
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            hasher.update(chunk)
    return hasher.hexdigest()


def record_store(path: str | Path, feature_set: str, generation: int, known_digest: str | None = None) -> StoreRecord:
    """The record of the store file ``path`` as it is now (hashed unless ``known_digest`` is given)."""
    return StoreRecord(feature_set, generation, known_digest or digest(path), *fingerprint(path))


def store_mismatch(path: str | Path, record: StoreRecord | None, generation: int, *, full: bool) -> str | None:
    """Why the store file ``path`` is not the one ``record`` describes (None when it is).

    ``full``: hash the file whatever its fingerprint (``index``); otherwise only when the fingerprint
    differs from the recorded one (readers).
    """
    name = Path(path).name
    if record is None:
        return f"the feature store {name} has no recorded checksum (written by an older xmodal, or not by index)"
    if record.generation != generation:
        return f"the checksum of {name} was recorded for generation {record.generation}"
    if not full and fingerprint(path) == record.fingerprint():
        return None
    if digest(path) != record.digest:
        return f"the feature store {name} is not the one the catalog recorded (its checksum differs)"
    return None
