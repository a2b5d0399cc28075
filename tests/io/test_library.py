"""The motion library on disk: labels, catalog + store round trip, re-indexing."""

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d
from app.io.errors import MotionFileError
from app.io.library import Catalog, MotionLibrary, discover, index_folder, parse_labels
from app.io.library.catalog import CATALOG_NAME, CatalogDamaged
from app.io.library.extract import file_features
from app.io.library.store import COARSE_TAG

CLASSES = ("squat", "jumping_jack", "rotate_arms")


def _write_clip(path: Path, motion_class: str, seed: int) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_c3d(generate_clip(motion_class, seed=seed, duration=4.0).markers, path)


@pytest.fixture()
def clips(tmp_path) -> Path:
    root = tmp_path / "clips"
    for motion_class in CLASSES:
        for seed in range(2):
            _write_clip(root / motion_class / f"{motion_class}_{seed}.c3d", motion_class, seed)
    return root


@pytest.mark.parametrize("name, folder, expected", [
    ("HDM_bd_squat1Reps_001_120.amc", "squat1Reps", ("squat1Reps", "bd", "hdm05-cut")),
    ("HDM_tr_rotateArmsBothBackward1Reps_012_120.amc", "x", ("rotateArmsBothBackward1Reps", "tr", "hdm05-cut")),
    ("HDM_bd_05-01_01_120.c3d", "walks", ("walks", "bd", "hdm05-take")),
    ("85_02.c3d", "jumps", ("jumps", "85", "cmu")),
    ("take.c3d", "punch", ("punch", "", "folder")),
])
def test_labels_from_names_and_folders(tmp_path, name, folder, expected):
    path = tmp_path / folder / name
    path.parent.mkdir()
    path.write_bytes(b"")
    labels = parse_labels(path)
    assert (labels.label, labels.actor, labels.scheme) == expected


def test_a_file_directly_in_the_root_gets_no_folder_class(tmp_path):
    path = tmp_path / "take.c3d"
    path.write_bytes(b"")
    assert parse_labels(path, root=tmp_path).label == ""


def test_catalog_and_store_round_trip(clips, tmp_path):
    lib = tmp_path / "lib"
    report = index_folder(clips, lib)
    assert len(report.added) == 6 and not report.failed
    library = MotionLibrary(lib)
    assert library.rate == 30.0
    assert sorted(d.label for d in library.documents) == sorted(CLASSES * 2)
    for fs, width in (("a", 15), ("ahat", 10), ("ghat", 10)):
        collection = library.features(fs)
        assert len(collection) == 6
        for record, stored in zip(collection.records, collection.sequences):
            expected = file_features(record.path, (fs,), 30.0).sequences[fs]
            assert stored.shape == (record.frames, width) and stored.dtype == np.float32
            np.testing.assert_array_equal(stored, expected)
            assert record.source_rate == 120.0 and record.format == "c3d"


def test_reindex_skips_unchanged_and_picks_up_changed_broken_and_removed(clips, tmp_path):
    lib = tmp_path / "lib"
    index_folder(clips, lib)
    before = {d.path: d for d in MotionLibrary(lib).documents}
    again = index_folder(clips, lib)
    assert len(again.unchanged) == 6 and not (again.added or again.updated or again.removed)

    changed = clips / "squat" / "squat_0.c3d"
    _write_clip(changed, "squat", seed=7)  # same name, other content
    (clips / "rotate_arms" / "rotate_arms_1.c3d").unlink()
    broken = clips / "squat" / "broken.c3d"
    broken.write_bytes(b"not a c3d file at all")
    messages = []
    report = index_folder(clips, lib, progress=lambda done, total, msg: messages.append((done, total, msg)))
    assert report.updated == [str(changed.resolve())]
    assert report.removed == [str((clips / "rotate_arms" / "rotate_arms_1.c3d").resolve())]
    assert list(report.failed) == [str(broken.resolve())] and "broken.c3d" not in report.failed[str(broken.resolve())]
    assert len(report.unchanged) == 4
    assert [m[0] for m in messages] == list(range(1, 7)) and all(m[1] == 6 for m in messages)
    assert any(m[2].startswith("failed: ") and "broken.c3d" in m[2] for m in messages)

    library = MotionLibrary(lib)
    after = {d.path: d for d in library.documents}
    assert len(after) == 5 and after[str(changed.resolve())].content_hash != before[str(changed.resolve())].content_hash
    assert str(broken.resolve()) in library.failures
    for record, stored in zip(library.features("ghat").records, library.features("ghat").sequences):
        np.testing.assert_array_equal(stored, file_features(record.path, ("ghat",), 30.0).sequences["ghat"])
    # the unchanged run wrote nothing (still generation 1); this one made generation 2, the only files left
    # (each feature set's store and its coarse summaries)
    assert sorted(p.name for p in (lib / "features").iterdir()) == sorted(
        name for fs in ("a", "ahat", "ghat") for name in (f"{fs}.g2.npy", f"{fs}.{COARSE_TAG}.g2.npy"))

    _write_clip(broken, "squat", seed=3)  # repaired
    fixed = index_folder(clips, lib)
    assert fixed.added == [str(broken.resolve())] and not fixed.failed
    assert not MotionLibrary(lib).failures


def test_should_stop_keeps_what_was_done(clips, tmp_path):
    lib = tmp_path / "lib"
    calls = []
    report = index_folder(clips, lib, progress=lambda *a: calls.append(a), should_stop=lambda: len(calls) >= 2)
    assert report.stopped and len(report.added) == 2
    assert len(MotionLibrary(lib).documents) == 2
    rest = index_folder(clips, lib)
    assert len(rest.unchanged) == 2 and len(rest.added) == 4


def test_rate_is_fixed_per_library(clips, tmp_path):
    lib = tmp_path / "lib"
    index_folder(clips, lib, rate=20.0)
    with Catalog(lib) as catalog:
        assert catalog.rate == 20.0
    with pytest.raises(MotionFileError, match="20 Hz"):
        index_folder(clips, lib, rate=30.0)
    assert MotionLibrary(lib).documents[0].frames == len(file_features(
        MotionLibrary(lib).documents[0].path, ("a",), 20.0).sequences["a"])


def test_not_a_library_is_a_clear_error(tmp_path):
    with pytest.raises(MotionFileError, match="not a motion library"):
        MotionLibrary(tmp_path)


def test_discover_treats_a_folder_of_xsens_exports_as_one_trial(tmp_path, clips):
    trial = tmp_path / "trial"
    trial.mkdir()
    header = "// Start Time: 0\n// Update Rate: 100.0Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n"
    for name in ("MT_0001.txt", "MT_0002.txt"):
        (trial / name).write_text(header + "1\t0\t0\t9.81\n")
    (trial / "notes.txt").write_text("hello")
    assert discover(tmp_path).count(trial) == 1
    assert all(p.suffix == ".c3d" for p in discover(clips))


def _break_meta_index(catalog: Path) -> None:
    """Change the key 'rate' in the meta table's index page only (to 'ratf': the page stays well formed
    and in order), so the index disagrees with its table."""
    db = sqlite3.connect(catalog)
    root = db.execute("SELECT rootpage FROM sqlite_master WHERE name = 'sqlite_autoindex_meta_1'").fetchone()[0]
    size = db.execute("PRAGMA page_size").fetchone()[0]
    db.close()
    data = bytearray(catalog.read_bytes())
    start = (root - 1) * size + data[(root - 1) * size:root * size].index(b"rate")
    data[start:start + 4] = b"ratf"
    catalog.write_bytes(bytes(data))


def test_an_index_that_disagrees_with_its_table_misleads_no_reader_and_the_writer_rebuilds(clips, tmp_path):
    lib = tmp_path / "lib"
    index_folder(clips, lib)
    before = MotionLibrary(lib)
    _break_meta_index(lib / CATALOG_NAME)
    db = sqlite3.connect(lib / CATALOG_NAME)
    assert db.execute("PRAGMA quick_check").fetchone()[0] == "ok"  # what the reader's check sees
    assert db.execute("PRAGMA integrity_check").fetchone()[0] != "ok"  # what the writer's check sees
    assert db.execute("SELECT value FROM meta WHERE key = 'rate'").fetchone() is None  # a lookup by the index
    db.close()
    after = MotionLibrary(lib)  # reads the tables, never the index
    assert after.rate == before.rate and after.documents == before.documents
    with pytest.raises(CatalogDamaged, match="integrity check failed"):
        Catalog(lib)
    report = index_folder(clips, lib)
    assert "integrity check failed" in report.repaired and len(MotionLibrary(lib).documents) == 6


def test_a_reader_writes_nothing_and_opens_while_a_writer_holds_the_write_lock(clips, tmp_path):
    lib = tmp_path / "lib"
    index_folder(clips, lib)
    catalog = lib / CATALOG_NAME
    content = catalog.read_bytes()
    writer = sqlite3.connect(catalog, timeout=0)
    writer.execute("BEGIN IMMEDIATE")  # the write lock an index run holds while it commits
    try:
        library = MotionLibrary(lib)  # a reader that wrote (even a no-op) would wait, then fail as locked
    finally:
        writer.rollback()
        writer.close()
    assert len(library.documents) == 6 and len(library.features("ghat")) == 6
    assert catalog.read_bytes() == content
