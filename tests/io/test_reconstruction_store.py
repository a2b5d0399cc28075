"""Knowledge bases on disk (app.io.reconstruction_store) and the reconstruction benchmark's bad-input lines."""

from __future__ import annotations

import numpy as np
import pytest

from app.io.errors import MotionFileError
from app.io.reconstruction_store import knowledge_base_of_files, load_knowledge_base, save_knowledge_base
from app.main import main

MOTIONS = ("squat1Reps/HDM_bd_squat1Reps_001_120.amc", "grabHighR/HDM_bk_grabHighR_005_120.amc")


def test_a_knowledge_base_survives_saving_and_loading(shared_data, tmp_path):
    paths = [shared_data / "hdm05" / "cut_amc" / m for m in MOTIONS]
    if not all(p.is_file() for p in paths):
        pytest.skip("the HDM05 cut motions are not in the shared data")
    kb = knowledge_base_of_files(paths, rate=50.0)
    assert kb.motion_actors == ("bd", "bk") and kb.motion_labels == ("squat1Reps", "grabHighR")
    path = save_knowledge_base(kb, tmp_path / "kb.npz")
    back = load_knowledge_base(path)
    assert back.sensor_names == kb.sensor_names and back.bone_dofs == kb.bone_dofs and back.rate == 50.0
    assert np.array_equal(back.local, kb.local) and np.array_equal(back.motion, kb.motion)
    assert [p.name for p in tmp_path.iterdir()] == ["kb.npz"]  # no temporary file left


def test_no_skeleton_motion_no_knowledge_base(tmp_path):
    with pytest.raises(MotionFileError, match="no skeleton motions"):
        knowledge_base_of_files([])
    (tmp_path / "walk.c3d").write_bytes(b"")
    with pytest.raises(MotionFileError):
        knowledge_base_of_files([tmp_path / "walk.c3d"])


def test_a_file_that_is_not_a_knowledge_base_is_refused(tmp_path):
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(MotionFileError, match="not a knowledge base"):
        load_knowledge_base(tmp_path / "other.npz")


def test_the_benchmark_without_motions_says_so_in_one_line(tmp_path, capsys):
    code = main(["evaluate", "--benchmark", "reconstruction", "--data", str(tmp_path), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "no HDM05 cut motions" in err
