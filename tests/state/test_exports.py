"""The CSV export service: atomic (old file or complete new one), gaps as empty fields."""

import csv

import numpy as np
import pytest

from app.state.exports import write_table_csv


def test_a_table_is_written_with_its_comment_header_and_gaps(tmp_path):
    path = write_table_csv(tmp_path / "t.csv", ["time_s", "x"], np.array([[0.0, 1.5], [0.01, np.nan]]),
                           "sensor: hip")
    lines = path.read_text().splitlines()
    assert lines[0] == "# sensor: hip"
    assert list(csv.reader(lines[1:])) == [["time_s", "x"], ["0", "1.5"], ["0.01", ""]]


def test_a_failing_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    import os
    path = tmp_path / "t.csv"
    path.write_text("old\n")

    def full_disk(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)  # the new content is written, then cannot be made durable
    with pytest.raises(OSError, match="No space left"):
        write_table_csv(path, ["a"], np.zeros((3, 1)))
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_a_missing_folder_is_an_os_error_naming_nothing_written(tmp_path):
    with pytest.raises(OSError):
        write_table_csv(tmp_path / "no" / "t.csv", ["a"], np.zeros((1, 1)))
    assert not (tmp_path / "no").exists()
