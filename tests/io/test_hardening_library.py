"""Round two of the hardening issue, defect 5: what ``query`` refuses as damage, ``index`` repairs; damage
that passed silently or gave exit 3 is refused naming the library."""

from __future__ import annotations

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
