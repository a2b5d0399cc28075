"""Round two of the hardening issue, defect 5: what ``query`` refuses as damage, ``index`` repairs; damage
that passed silently or gave exit 3 is refused naming the library."""

from __future__ import annotations

import os
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from app.io.library.catalog import CATALOG_NAME
from app.main import main


@pytest.fixture
def library(shared_data, tmp_path) -> tuple[Path, Path, Path]:
    docs = tmp_path / "docs"
    (docs / "asf").mkdir(parents=True)
    for path in sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[:3]:
        shutil.copy(path, docs / path.name)
    shutil.copy(shared_data / "hdm05/asf/HDM_dg.asf", docs / "asf")
    assert main(["index", str(docs), "--out", str(tmp_path / "lib"), "--sets", "ghat", "--quiet"]) == 0
    return tmp_path / "lib", docs, sorted(docs.glob("*.amc"))[0]


def _sql(lib: Path, *statements) -> None:
    db = sqlite3.connect(lib / CATALOG_NAME)
    with db:
        for statement in statements:
            db.execute(statement)
    db.close()


def _edit_keeping_mtime(path: Path) -> None:
    """Same shape, finite values, other content; the modification time set back as it was."""
    info = path.stat()
    store = np.load(path)
    np.save(path, (store[::-1] * 0.5).astype(np.float32))
    os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns))
    assert path.stat().st_size == info.st_size


DAMAGE = {
    "frames off by one": lambda lib: _sql(lib, "UPDATE documents SET frames = frames + 1 WHERE id = 1"),
    "overlapping segments": lambda lib: _sql(
        lib, "UPDATE segments SET start = start - 1, stop = stop - 1 WHERE doc_id = 2"),
    "segment stop past the store": lambda lib: _sql(
        lib, "UPDATE segments SET stop = stop + 100000 WHERE doc_id = 3",
        "UPDATE documents SET frames = frames + 100000 WHERE id = 3"),
    "no segments": lambda lib: _sql(lib, "DELETE FROM segments"),
    "BLOB label": lambda lib: _sql(lib, "UPDATE documents SET label = X'00ff' WHERE id = 1"),
    "stored rate 1e6": lambda lib: _sql(lib, "UPDATE meta SET value = '1000000.0' WHERE key = 'rate'"),
    "values edited, modification time put back": lambda lib: _edit_keeping_mtime(lib / "features" / "ghat.g1.npy"),
    "wrong-width store": lambda lib: np.save(lib / "features" / "ghat.g1.npy",
                                             np.zeros((len(np.load(lib / "features" / "ghat.g1.npy")), 9), np.float32)),
    "width-0 store": lambda lib: np.save(lib / "features" / "ghat.g1.npy",
                                         np.zeros((len(np.load(lib / "features" / "ghat.g1.npy")), 0), np.float32)),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_what_query_refuses_as_damage_index_repairs(library, capsys, damage):
    lib, docs, query = library
    DAMAGE[damage](lib)
    query_args = [str(a) for a in ("query", query, "--library", lib, "--set", "ghat", "-k", "2")]
    assert main(query_args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "library damaged" in err[0] and str(lib) in err[0], err
    assert query.name not in err[0]  # the library is at fault, not the query file
    assert main(["index", str(docs), "--out", str(lib), "--sets", "ghat", "--quiet"]) == 0
    assert "rebuilt" in capsys.readouterr().out
    assert main(query_args) == 0


def test_a_reader_opened_before_an_index_run_reads_the_new_generation_not_damage(library, shared_data):
    from app.io.library import MotionLibrary
    lib, docs, _ = library
    reader = MotionLibrary(lib)  # the catalog of generation 1 is read now
    extra = sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[3]
    shutil.copy(extra, docs / extra.name)
    assert main(["index", str(docs), "--out", str(lib), "--sets", "ghat", "--quiet"]) == 0  # generation 2
    assert len(reader.features("ghat").records) == 4


def _query(lib: Path, query: Path, feature_set: str = "ghat") -> list[str]:
    return [str(a) for a in ("query", query, "--library", lib, "--set", feature_set, "-k", "2")]


def _one_damage_line(capsys, lib: Path) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "library damaged" in err[0] and "run xmodal index again" in err[0], err
    assert str(lib) in err[0]
    return err[0]


def test_an_ahat_store_copied_over_the_ghat_store_is_refused_then_rebuilt(library, capsys):
    """Same width (10), as many rows, finite values: only the checksum tells them apart."""
    _, docs, query = library
    lib = docs.parent / "every-set"
    assert main(["index", str(docs), "--out", str(lib), "--quiet"]) == 0  # every feature set
    ghat = lib / "features" / "ghat.g1.npy"
    shutil.copyfile(lib / "features" / "ahat.g1.npy", ghat)  # in place: the same inode, as `cp` does
    assert main(_query(lib, query)) == 2
    assert "checksum" in _one_damage_line(capsys, lib)
    assert main(["index", str(docs), "--out", str(lib), "--quiet"]) == 0
    assert "rebuilt" in capsys.readouterr().out
    assert main(_query(lib, query)) == 0
    assert not np.array_equal(np.load(next((lib / "features").glob("ghat.g*.npy"))),
                              np.load(next((lib / "features").glob("ahat.g*.npy"))))


def test_index_hashes_every_store_in_full_even_when_its_fingerprint_is_unchanged(library, capsys):
    """The readers trust an unchanged (size, mtime, ctime, inode); index does not: a recorded digest that
    no longer matches the file is found by index and rebuilt."""
    lib, docs, query = library
    _sql(lib, "UPDATE stores SET digest = 'f' || substr(digest, 2)")
    assert main(_query(lib, query)) == 0  # the fingerprint matches: no hash on a query open
    capsys.readouterr()
    assert main(["index", str(docs), "--out", str(lib), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "rebuilt" in out and "checksum" in out


def test_a_library_without_checksums_is_refused_until_index_records_them(library, capsys):
    """A library written before the catalog recorded its stores (or with that table dropped)."""
    lib, docs, query = library
    _sql(lib, "DROP TABLE stores")
    assert main(_query(lib, query)) == 2
    assert "no recorded checksum" in _one_damage_line(capsys, lib)
    assert main(["index", str(docs), "--out", str(lib), "--quiet", "--sets", "ghat"]) == 0
    assert "3 unchanged" in capsys.readouterr().out  # recorded, nothing re-read
    assert main(_query(lib, query)) == 0


def test_a_store_whose_metadata_changed_but_not_its_content_is_accepted(library, capsys):
    """chmod changes the change time: the reader hashes, finds the recorded digest, reads on; index
    then records the new fingerprint."""
    lib, docs, query = library
    from app.io.library.catalog import Catalog
    from app.io.library.integrity import fingerprint
    store = lib / "features" / "ghat.g1.npy"
    os.chmod(store, 0o600)
    assert main(_query(lib, query)) == 0
    assert main(["index", str(docs), "--out", str(lib), "--quiet", "--sets", "ghat"]) == 0
    assert "rebuilt" not in capsys.readouterr().out
    with Catalog(lib) as catalog:
        assert catalog.stores()["ghat"].fingerprint() == fingerprint(store)


def _features_a_file(lib: Path) -> None:
    shutil.rmtree(lib / "features")
    (lib / "features").write_text("not a folder")


def _catalog_a_symlink_loop(lib: Path) -> None:
    (lib / CATALOG_NAME).unlink()
    (lib / CATALOG_NAME).symlink_to(lib / "loop")
    (lib / "loop").symlink_to(lib / CATALOG_NAME)


@pytest.mark.parametrize("damage", [_features_a_file, _catalog_a_symlink_loop])
def test_a_library_whose_parts_are_the_wrong_kind_of_file_is_one_line(library, capsys, damage):
    """Issue 22, defect 5: `features` a file, the catalog a symbolic-link loop (exit 3 before)."""
    lib, docs, query = library
    damage(lib)
    assert main(_query(lib, query)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(lib) in err[0] and len(err[0]) <= 300, err
    code = main(["index", str(docs), "--out", str(lib), "--sets", "ghat", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code in (0, 2) and (code == 0 or (len(err) == 1 and str(lib) in err[0])), (code, err)
