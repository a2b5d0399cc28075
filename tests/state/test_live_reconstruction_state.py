"""The live reconstruction's Qt-free side: device units to poses, its refusals, a unit lost mid-stream, and the
child process the window runs it in."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from app.core.placements import PAPER_SENSORS
from app.core.reconstruction import ReconstructionInputError
from app.state.capture import reconstruction as rec


@pytest.fixture(scope="module")
def library(shared_data, tmp_path_factory):
    root = tmp_path_factory.mktemp("reconstruction_library")
    (root / "asf").mkdir()
    (root / "asf" / "HDM_bd.asf").symlink_to(shared_data / "hdm05" / "asf" / "HDM_bd.asf")
    for amc in sorted((shared_data / "hdm05" / "cut_amc" / "squat1Reps").glob("HDM_bd_*.amc"))[:6]:
        (root / amc.name).symlink_to(amc)
    return root


@pytest.fixture(scope="module")
def kb_and_units(library, shared_data):
    from app.io.reconstruction_library import library_knowledge_base, recording_units
    kb, path = library_knowledge_base(library)
    units = recording_units(shared_data / "hdm05" / "cut_amc" / "squat1Reps" / "HDM_tr_squat1Reps_041_120.amc",
                            kb.rate)
    return kb, path, units


def _block(units, start, stop, names=PAPER_SENSORS):
    cols = [units.names.index(n) for n in names]
    return SimpleNamespace(counter=np.arange(start, stop), acc=units.acc[start:stop][:, cols],
                           quat=units.quat[start:stop][:, cols], received=np.full(stop - start, 1.0))


def test_device_units_become_poses_and_a_lost_unit_is_held(kb_and_units, library):
    kb, _path, units = kb_and_units
    live = rec.live_reconstructor(kb, str(library), PAPER_SENSORS, kb.rate)
    first = live.feed(_block(units, 0, 40))
    assert first.counter == 39 and first.joints.shape == (live.skeleton.n_bones, 3) and first.held == ()
    assert live.feed(_block(units, 0, 40)) is None  # nothing new
    assert np.allclose(first.joints[0, :2], 0.0)  # drawn in place
    block = _block(units, 40, 80)
    block.acc[:, 1] = np.nan
    lost = live.feed(block)
    assert lost.held == ("left_lower_arm",) and np.isfinite(lost.joints).all()
    assert not np.allclose(lost.joints, first.joints)  # the body went on with the other units


def test_units_and_rates_the_knowledge_base_cannot_take_are_refused(kb_and_units, library):
    kb, _path, _units = kb_and_units
    with pytest.raises(ReconstructionInputError, match="the device has the units hip, left_lower_arm; .* needs "
                                                       "hip, left_lower_arm, right_lower_arm"):
        rec.live_reconstructor(kb, str(library), ("hip", "left_lower_arm"), kb.rate)
    with pytest.raises(ReconstructionInputError, match="runs at 50 Hz, the knowledge base at 100 Hz"):
        rec.live_reconstructor(kb, str(library), PAPER_SENSORS, 50.0)


def test_the_child_process_gives_the_same_poses_as_in_process(kb_and_units, library):
    from app.state.capture.reconstruction_process import ReconstructionProcess

    kb, path, units = kb_and_units
    here = rec.live_reconstructor(kb, str(library), PAPER_SENSORS, kb.rate)
    child = ReconstructionProcess(path, str(library), PAPER_SENSORS, kb.rate)
    try:
        for start in (0, 25, 60):
            a, b = here.feed(_block(units, start, start + 25)), child.feed(_block(units, start, start + 25))
            np.testing.assert_allclose(b.joints, a.joints, atol=1e-9)
            assert (a.confidence, a.similar, a.counter) == (b.confidence, b.similar, b.counter)
        assert child.names == PAPER_SENSORS and child.skeleton.names == here.skeleton.names
    finally:
        child.close()
    assert not child.process.is_alive()
    with pytest.raises(ReconstructionInputError, match="runs at 60 Hz"):
        ReconstructionProcess(path, str(library), PAPER_SENSORS, 60.0)


def test_a_backlog_of_samples_gives_the_newest_frames_pose(kb_and_units, library):
    kb, _path, units = kb_and_units
    step = rec.live_reconstructor(kb, str(library), PAPER_SENSORS, kb.rate)
    poses = [step.feed(_block(units, t, t + 1)) for t in range(90)]  # one frame at a time: no backlog
    queued = rec.live_reconstructor(kb, str(library), PAPER_SENSORS, kb.rate)
    queued.feed(_block(units, 0, 10))
    newest = queued.feed(_block(units, 10, 90))  # 80 frames queued at once
    assert newest.counter == 89 == poses[-1].counter
    to_newest = np.linalg.norm(newest.joints - poses[-1].joints, axis=1).mean()
    to_old = np.linalg.norm(newest.joints - poses[9].joints, axis=1).mean()
    assert to_newest < 0.5 * to_old, f"{100 * to_newest:.1f} cm from the newest pose, {100 * to_old:.1f} from the old"


def test_the_child_process_is_started_with_one_blas_thread_and_the_users_choice_kept(monkeypatch):
    import os

    from app.state.capture.reconstruction_process import single_threaded_blas

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    with single_threaded_blas():
        assert os.environ["OPENBLAS_NUM_THREADS"] == "1" and os.environ["OMP_NUM_THREADS"] == "3"
    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"


def test_the_true_body_follows_the_device_counter_through_its_wrap_and_loops():
    from app.state.capture.reconstruction_truth import TruthTrack

    joints = np.arange(20 * 2 * 3, dtype=float).reshape(20, 2, 3)
    # the device's 16-bit counter was 65530 at the file's first sample; the buffer unwraps it
    track = TruthTrack("f.amc", joints, np.array([[0, 1]]), start=65530, period=20)
    assert track.frame_of(65530 + 3) == 3
    assert track.frame_of(65536 + 4) == 10  # past the device's wrap
    assert track.frame_of(65530 + 20 + 5) == 5  # the device loops the file
    np.testing.assert_array_equal(track.joints_at(65530 + 45), joints[5])
    # a replay's start is the buffer's (unwrapped) counter already; a period longer than the frames holds the last
    replayed = TruthTrack("f.amc", joints, np.array([[0, 1]]), start=70000, period=25, wrapped=False)
    assert replayed.frame_of(70000 + 22) == 19 and replayed.frame_of(70000 + 26) == 1


def test_a_file_without_a_skeleton_has_no_true_body(shared_data):
    from app.io.errors import MotionFileError
    from app.state.capture.reconstruction_truth import truth_track

    markers = next(iter(sorted((shared_data / "c3d_misc").rglob("*.c3d"))), None)
    if markers is None:
        pytest.skip("no C3D file in the shared data")
    with pytest.raises(MotionFileError, match="not a skeleton motion"):
        truth_track(markers, 100.0, 0)


def test_a_replay_port_of_a_file_that_is_no_recording_says_which_file(tmp_path):
    from app.io.errors import MotionFileError
    from app.state.capture.device import CaptureRequest, open_connection, replay_port

    bad = tmp_path / "notes.txt"
    bad.write_text("not a recording\n", encoding="utf-8")
    with pytest.raises(MotionFileError) as caught:
        open_connection(CaptureRequest(port=replay_port(bad)), None)
    assert str(bad) in str(caught.value) and "\n" not in str(caught.value)
