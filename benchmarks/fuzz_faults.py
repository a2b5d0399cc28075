"""Fault families of the fuzz corpus: damaged libraries, and FIFOs, folders or devices where a file is expected.

Like :mod:`fuzz_corpus`, every case is drawn from a generator seeded by
``(seed, family, number)``.  ``library`` copies a small library made by the
runner (``src["library"]``) into the case folder, damages it, then runs
``query`` on it (which must refuse it by name) or ``index`` (which must repair it).
"""

from __future__ import annotations

import os
import random
import shutil
import sqlite3
from pathlib import Path

from fuzz_corpus import Case, _rng, flip_bytes

LIBRARY_DAMAGE = ("truncate catalog", "flip catalog bytes", "generation abc", "rate 0", "npy header", "npy nan",
                  "npy truncate", "npy missing", "catalog empty file")


def damage_library(folder: Path, kind: str, rng: random.Random) -> None:
    """Damage a library folder in place (see :data:`LIBRARY_DAMAGE`)."""
    catalog = folder / "catalog.sqlite"
    stores = sorted((folder / "features").glob("*.npy"))
    store = rng.choice(stores)
    if kind == "truncate catalog":
        data = catalog.read_bytes()
        catalog.write_bytes(data[:rng.randrange(1, len(data))])
    elif kind == "flip catalog bytes":
        catalog.write_bytes(flip_bytes(catalog.read_bytes(), rng, rng.randrange(1, 40)))
    elif kind in ("generation abc", "rate 0"):
        db = sqlite3.connect(catalog)
        with db:
            key, value = ("generation", "abc") if kind == "generation abc" else ("rate", "0")
            db.execute("UPDATE meta SET value = ? WHERE key = ?", (value, key))
        db.close()
    elif kind == "npy header":
        store.write_bytes(flip_bytes(store.read_bytes(), rng, 3, 0, 128))
    elif kind == "npy nan":
        data = bytearray(store.read_bytes())
        k = rng.randrange(128, len(data) - 64)
        data[k:k + 64] = b"\xff\xff\xc0\x7f" * 16  # float32 NaN
        store.write_bytes(bytes(data))
    elif kind == "npy truncate":
        data = store.read_bytes()
        store.write_bytes(data[:rng.randrange(1, len(data))])
    elif kind == "npy missing":
        store.unlink()
    else:
        catalog.write_bytes(b"")


def library_case(src: dict, seed: int, number: int) -> Case:
    """A damaged copy of a small library (``src["library"]``: folder made by the runner), then ``query``
    or ``index`` (which must repair it)."""
    rng = _rng(seed, "library", number)
    kind = rng.choice(LIBRARY_DAMAGE)
    command = rng.choice(("query", "index"))

    def prepare(folder: Path) -> None:
        shutil.copytree(src["library"], folder / "lib")
        damage_library(folder / "lib", kind, rng)

    query = src["library_query"]
    argv = (["query", str(query), "--library", "{dir}/lib", "--set", "ghat", "-k", "3"] if command == "query"
            else ["index", str(query.parent), "--out", "{dir}/lib", "--quiet"])
    return Case("library", number, f"{kind}, then {command}", {}, argv, prepare)


def special_case(src: dict, seed: int, number: int) -> Case:
    """A FIFO, a folder or a device where a motion file or log is expected."""
    rng = _rng(seed, "special", number)
    suffix = rng.choice((".c3d", ".amc", ".txt", ".csv", ".mvnx", ".xbus", ".asf"))
    kind = rng.choice(("fifo", "folder", "device"))

    def prepare(folder: Path) -> None:
        target = folder / f"thing{suffix}"
        if kind == "fifo":
            os.mkfifo(target)
        elif kind == "folder":
            target.mkdir()
        else:
            target.symlink_to("/dev/zero")

    argv = (["replay", f"{{dir}}/thing{suffix}", "--out", "{dir}/out"] if suffix == ".xbus"
            else ["info", f"{{dir}}/thing{suffix}"])
    return Case("special", number, f"{kind} named thing{suffix}", {}, argv, prepare)


FAULT_FAMILIES = {"library": library_case, "special": special_case}
