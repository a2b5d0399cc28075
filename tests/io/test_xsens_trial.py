"""Combining per-sensor files of a trial, the device mapping, and the MT Manager writer."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.io.errors import MotionFileError
from app.io.xsens.mtmanager import read_mtmanager
from app.io.xsens.trial import load_device_mapping, read_xsens_trial
from app.io.xsens.writer import write_mtmanager
from app.paths import resource


@pytest.fixture
def xsens(shared_data):
    return shared_data / "xsens"


def test_neura_sparse_mapping_resource():
    mapping = load_device_mapping(resource("devices", "neura_sparse.toml"))
    assert mapping["00B40B91"] == "hip"
    assert mapping["00B40BA5"] == "left_lower_leg" and mapping["00B40C35"] == "right_lower_leg"
    assert {mapping[d] for d in ("00B40C45", "00B40C3C", "00B40C44", "00B40C47", "00B40C55", "00B40C48")} == {
        "left_upper_leg", "right_upper_leg", "left_ankle", "right_ankle", "left_foot", "right_foot"}
    assert load_device_mapping("neura_sparse") == mapping


def test_bad_mapping_files(tmp_path):
    (tmp_path / "a.toml").write_text("[[sensors]]\nname = 'hip'\n")
    with pytest.raises(MotionFileError, match="needs both device_id and name"):
        load_device_mapping(tmp_path / "a.toml")
    (tmp_path / "b.toml").write_text("sensors = [")
    with pytest.raises(MotionFileError, match="not valid TOML"):
        load_device_mapping(tmp_path / "b.toml")


@pytest.mark.data
def test_walk_trial_combines_all_sensors(xsens):
    mapping = load_device_mapping("neura_sparse")
    trial = read_xsens_trial(xsens / "neura_sparse_walk", mapping)
    # all eleven MTw files cover counters 27626..30128; the README's 955 samples are the
    # Vicon-aligned window inside it (data-list.csv: frames 1120..2074), not the IMU span
    assert trial.n_frames == 2503 and trial.rate == 100.0
    assert trial.provenance.details["counter_span"] == (27626, 30128)
    assert set(mapping.values()) <= set(trial.names)
    assert {"00B40C49", "00B40C4A"} <= set(trial.names)  # undocumented units keep their id
    hip = trial.sensor("hip")
    assert hip.device_id == "00B40B91"
    single = read_mtmanager(xsens / "neura_sparse_walk" / "S02-Trial-Walk-1-000_00B40B91.txt").sensors[0]
    np.testing.assert_array_equal(hip.acc, single.acc)
    # the calibration tables and Vicon CSVs in the folder are not taken for sensors
    assert all(p.endswith(".txt") and "Calib" not in p for p in trial.provenance.details["files"])


@pytest.mark.data
def test_static_trial_with_headerless_files_takes_the_trial_rate(xsens):
    trial = read_xsens_trial(xsens / "neura_sparse_static", load_device_mapping("neura_sparse"))
    assert trial.n_frames == 366 and trial.rate == 100.0
    assert np.isfinite(trial.sensor("left_ankle").acc).all()


@pytest.mark.data
def test_opensense_trial_is_cut_to_the_common_span(xsens):
    trial = read_xsens_trial(xsens / "opensense")
    assert len(trial.sensors) == 8
    assert trial.n_frames == 2432  # the shortest file, 00B421E6 (counters 472..2903)
    assert trial.provenance.details["trimmed"]["00B4227D"] == (0, 73)


def _track(name, counter, device_id=None, n=None):
    counter = np.asarray(counter)
    t = np.arange(len(counter), dtype=float)
    acc = np.column_stack([t, -t, 9.81 + 0 * t]) + 0.123456789
    return SensorTrack(name=name, acc=acc, gyr=acc / 7, mag=acc / 11,
                       quat=np.tile([0.5, 0.5, -0.5, 0.5], (len(t), 1)), counter=counter, device_id=device_id)


def _recording(*tracks, rate=100.0):
    return InertialRecording(sensors=tracks, rate=rate, provenance=Provenance("synthetic", "virtual"))


def test_sensors_are_aligned_on_the_counter_across_a_wrap(tmp_path):
    # a's raw counter wraps inside its file; c's file starts after the wrap, so read
    # alone it unwraps from 0 and must be moved into the cycle of the others
    a = _track("a", np.arange(65530, 65540))
    b = _track("b", np.arange(65534, 65544))
    paths = write_mtmanager(_recording(a, b), tmp_path, stem="t")
    paths += write_mtmanager(_recording(_track("c", np.arange(0, 12))), tmp_path, stem="u")
    trial = read_xsens_trial(paths)
    assert trial.provenance.details["counter_span"] == (65536, 65539)
    assert trial.n_frames == 4
    np.testing.assert_allclose(trial.sensor("a").acc[0, 0], 6.123456789)
    np.testing.assert_allclose(trial.sensor("b").acc[0, 0], 2.123456789)
    np.testing.assert_allclose(trial.sensor("c").acc[0, 0], 0.123456789)


def test_sensors_that_do_not_overlap_are_reported(tmp_path):
    paths = write_mtmanager(_recording(_track("early", np.arange(100, 110))), tmp_path, stem="a")
    paths += write_mtmanager(_recording(_track("late", np.arange(500, 510))), tmp_path, stem="b")
    with pytest.raises(MotionFileError, match="do not overlap.*early: 100..109.*late: 500..509"):
        read_xsens_trial(paths)


def test_different_rates_are_refused(tmp_path):
    paths = write_mtmanager(_recording(_track("x", np.arange(10))), tmp_path, stem="a")
    paths += write_mtmanager(_recording(_track("y", np.arange(10)), rate=50.0), tmp_path, stem="b")
    with pytest.raises(MotionFileError, match="share a rate"):
        read_xsens_trial(paths)


def test_a_unit_named_by_its_device_id_is_not_named_twice(tmp_path):
    """Issue 24, point 7: ``take_cli-00300A10_00300A10.txt`` repeated the id; MT Manager's own pattern
    ``<stem>_<DEVICEID>.txt`` is used, and the id reads back from the name and the header."""
    from app.io.xsens.names import device_id_from_filename
    from app.io.xsens.writer import ExportSensor, file_name
    unit = _track("00300A10", np.arange(10), device_id="00300A10")
    paths = write_mtmanager(_recording(unit, _track("hip", np.arange(10), device_id="00B40B91")), tmp_path,
                            stem="take_cli")
    assert [p.name for p in paths] == ["take_cli_00300A10.txt", "take_cli-hip_00B40B91.txt"]
    assert [device_id_from_filename(p) for p in paths] == ["00300A10", "00B40B91"]
    assert [s.device_id for s in read_xsens_trial(paths).sensors] == ["00300A10", "00B40B91"]
    assert file_name("t", ExportSensor("00300a10", "00300A10")) == "t_00300A10.txt"  # any case
    assert file_name("../t", ExportSensor("../x", "00300A10")) == "t-x_00300A10.txt"  # still sanitised


def test_round_trip_keeps_numbers_names_and_gaps(tmp_path):
    hip = _track("hip", np.arange(1000, 1020), device_id="00B40B91")
    acc = np.array(hip.acc)
    acc[5:8] = np.nan  # a gap
    quat = np.array(hip.quat)
    quat[12] = np.nan  # orientation missing alone
    hip = replace(hip, acc=acc, gyr=np.where(np.isnan(acc), np.nan, hip.gyr), quat=quat)
    shank = _track("left_lower_leg", np.arange(1000, 1020))
    shank = replace(shank, mag=np.full((20, 3), np.nan), acc=shank.acc * 1e-4 + np.pi)
    original = _recording(hip, shank, rate=120.0)
    paths = write_mtmanager(original, tmp_path / "out", stem="demo")
    assert [p.name for p in paths] == ["demo-hip_00B40B91.txt", "demo-left_lower_leg.txt"]
    back = read_xsens_trial(paths)
    assert back.names == original.names and back.rate == 120.0
    for before, after in zip(original.sensors, back.sensors):
        for field in ("acc", "gyr", "mag", "quat"):
            x, y = getattr(before, field), getattr(after, field)
            np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
            np.testing.assert_allclose(y[np.isfinite(y)], x[np.isfinite(x)], rtol=1e-8)
        np.testing.assert_array_equal(after.counter, before.counter)
    assert back.sensor("hip").device_id == "00B40B91"
    assert back.sensor("left_lower_leg").device_id is None


def test_written_file_is_a_current_generation_export(tmp_path):
    path = write_mtmanager(_recording(_track("right_foot", np.arange(3))), tmp_path, stem="s")[0]
    lines = path.read_text().splitlines()
    assert lines[1] == "// Update Rate: 100.0Hz"
    assert "// Body Place: right_foot" in lines
    column_line = next(line for line in lines if line.startswith("PacketCounter"))
    assert column_line.split("\t") == ["PacketCounter", "Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z",
                                       "Mag_X", "Mag_Y", "Mag_Z", "Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"]
    assert read_mtmanager(path).sensors[0].name == "right_foot"


def test_writer_wraps_the_counter(tmp_path):
    path = write_mtmanager(_recording(_track("hip", np.arange(65535, 65538))), tmp_path, stem="w")[0]
    counters = [line.split("\t")[0] for line in path.read_text().splitlines()[-3:]]
    assert counters == ["65535", "0", "1"]
    np.testing.assert_array_equal(read_mtmanager(path).sensors[0].counter, [65535, 65536, 65537])


@pytest.mark.data
def test_real_trial_round_trip(xsens, tmp_path):
    trial = read_xsens_trial(xsens / "neura_sparse_walk", load_device_mapping("neura_sparse"))[100:400]
    back = read_xsens_trial(write_mtmanager(trial, tmp_path, stem="walk"))
    assert back.names == trial.names
    for before, after in zip(trial.sensors, back.sensors):
        np.testing.assert_allclose(after.acc, before.acc, rtol=1e-8)
        np.testing.assert_allclose(after.quat, before.quat, rtol=1e-8)
        assert after.device_id == before.device_id


def test_trial_errors(tmp_path):
    with pytest.raises(MotionFileError, match="holds no MT Manager or Xsens DOT exports"):
        read_xsens_trial(tmp_path)
    (tmp_path / "notes.txt").write_text("hello\n")
    with pytest.raises(MotionFileError, match="is not an MT Manager or Xsens DOT export"):
        read_xsens_trial([tmp_path / "notes.txt"])


def test_a_folder_of_other_motion_files_says_what_it_holds(tmp_path):
    (tmp_path / "a.amc").write_text(":FULLY-SPECIFIED\n")
    (tmp_path / "b.c3d").write_bytes(b"\0" * 512)
    with pytest.raises(MotionFileError, match=r"holds 1 AMC, 1 C3D files: open one of them"):
        read_xsens_trial(tmp_path)
