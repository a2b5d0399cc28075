"""The atomic writer: the target holds the old content or the new, never a part; nothing is left behind."""

from __future__ import annotations

import os
import stat

import pytest

from app.io.atomic import atomic_write, commit, temporary_path, write_text_atomic


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "report.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as handle:
            handle.write("half of the new")
            raise RuntimeError("disk full, say")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.csv"]


def test_a_finished_write_replaces_the_file_with_the_usual_mode(tmp_path):
    target = tmp_path / "mapping.toml"
    write_text_atomic(target, "a = 1\n")
    assert target.read_text() == "a = 1\n"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask  # not mkstemp's private 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mapping.toml"]


def test_temporary_names_are_unique_and_beside_the_target(tmp_path):
    target = tmp_path / "ghat.g2.npy"
    first, second = temporary_path(target, ".partial"), temporary_path(target, ".partial")
    assert first != second and first.parent == second.parent == tmp_path
    assert first.name.endswith(".partial") and first.name.startswith(".ghat.g2.npy.")
    first.write_bytes(b"data")
    commit(first, target)
    second.unlink()
    assert target.read_bytes() == b"data" and sorted(tmp_path.iterdir()) == [target]


def test_an_npz_archive_replaces_its_file_whole_or_not_at_all(tmp_path):
    import numpy as np

    from app.io.atomic import write_npz_atomic

    path = tmp_path / "arrays.npz"
    write_npz_atomic(path, {"a": np.arange(3)})
    write_npz_atomic(path, {"a": np.arange(5), "b": np.ones(2)}, compressed=True)
    with np.load(path) as z:
        assert sorted(z.files) == ["a", "b"] and z["a"].tolist() == [0, 1, 2, 3, 4]

    class Unsavable:
        def __array__(self, *args, **kwargs):
            raise RuntimeError("cannot be saved")

    with pytest.raises(RuntimeError, match="cannot be saved"):
        write_npz_atomic(path, {"a": Unsavable()})
    with np.load(path) as z:  # the old archive, whole; no temporary file left beside it
        assert z["a"].tolist() == [0, 1, 2, 3, 4]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arrays.npz"]
