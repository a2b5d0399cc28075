"""Xsens DOT CSV, MVNX, and format detection."""

from __future__ import annotations

import numpy as np
import pytest

from app.core.rotations import rotate, rotate_inverse
from app.io.errors import MotionFileError
from app.io.xsens.detect import detect_xsens_format
from app.io.xsens.dot import read_xsens_dot
from app.io.xsens.mvnx import read_mvnx
from app.io.xsens.names import body_place

G = np.array([0.0, 0.0, 9.81])


@pytest.fixture
def xsens(shared_data):
    return shared_data / "xsens"


@pytest.mark.data
@pytest.mark.parametrize("stem, place", [("Pelvis", "hip"), ("LTibia", "left_lower_leg"),
                                         ("RTibia", "right_lower_leg"), ("LFemur", "left_upper_leg"),
                                         ("RFemur", "right_upper_leg")])
def test_dot_files_load(xsens, stem, place):
    path = next((xsens / "dot").glob(f"{stem}_*.csv"))
    recording = read_xsens_dot(path)
    track = recording.sensors[0]
    assert recording.rate == 60.0 and track.name == place
    assert recording.provenance.format == "xsens_dot"
    lines = path.read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("PacketCounter"))
    first = np.array(lines[k + 1].split(","), dtype=float)
    np.testing.assert_allclose(track.quat[0], first[2:6])
    np.testing.assert_allclose(track.global_acc[0], first[6:9])
    ok = np.isfinite(track.quat).all(axis=1)
    np.testing.assert_allclose(np.linalg.norm(track.quat[ok], axis=1), 1.0, atol=1e-5)
    # local acc = q̄[free + g], so turning it back gives free + g
    np.testing.assert_allclose(rotate(track.quat[ok], track.acc[ok]), track.global_acc[ok] + G, atol=1e-9)
    np.testing.assert_array_equal(np.isnan(track.acc[:, 0]), ~ok)


@pytest.mark.data
def test_dot_dropped_packets_become_gaps(xsens):
    recording = read_xsens_dot(next((xsens / "dot").glob("LFemur_*.csv")))
    # 195 packets with counters 1..352: the SampleTimeFine steps (16667 µs per counter step) confirm the holes
    assert recording.n_frames == 352
    assert recording.provenance.details["dropped_samples"] == 157
    assert np.isnan(recording.sensors[0].acc).any(axis=1).sum() == 157


@pytest.mark.data
def test_mvnx_with_sensor_acceleration(xsens):
    recording = read_mvnx(xsens / "mvnx" / "Meri-020.mvnx")
    assert recording.rate == 240.0 and recording.n_frames == 4 and len(recording.sensors) == 17
    assert recording.names[0] == "hip" and "left_lower_leg" in recording.names
    pelvis = recording.sensor("Pelvis")
    np.testing.assert_allclose(pelvis.quat[0], [0.031675, 0.560442, -0.016107, -0.827431])
    np.testing.assert_allclose(pelvis.acc[0], [-9.026212, 0.558642, 3.671129])
    # sensorAcceleration is local with gravity: it agrees with q̄[g] (the subject stands still)
    for track in recording.sensors:
        expected = rotate_inverse(track.quat, G)
        cos = np.sum(expected * track.acc, 1) / (9.81 * np.linalg.norm(track.acc, axis=1))
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 3.0, track.name
    assert np.isfinite(pelvis.gyr).all()


@pytest.mark.data
def test_mvnx_with_free_acceleration(xsens):
    recording = read_mvnx(xsens / "mvnx" / "test_mocap.mvnx")
    assert recording.rate == 60.0 and recording.n_frames == 112 and len(recording.sensors) == 11
    for track in recording.sensors:
        np.testing.assert_allclose(np.linalg.norm(track.quat, axis=1), 1.0, atol=1e-5)
        np.testing.assert_allclose(rotate(track.quat, track.acc), track.global_acc + G, atol=1e-9)
        assert np.isnan(track.gyr).all() and np.isfinite(track.mag).all()
    np.testing.assert_array_equal(recording.sensors[0].counter, np.arange(112))


def test_mvnx_errors(tmp_path):
    (tmp_path / "a.mvnx").write_text("<mvnx><subject frameRate='60'><sensors/></subject></mvnx>")
    with pytest.raises(MotionFileError, match="lists no inertial sensors"):
        read_mvnx(tmp_path / "a.mvnx")
    (tmp_path / "b.mvnx").write_text("<mvnx><subject")
    with pytest.raises(MotionFileError, match="not valid XML"):
        read_mvnx(tmp_path / "b.mvnx")
    (tmp_path / "c.mvnx").write_text(
        "<mvnx><subject frameRate='60'><sensors><sensor label='Pelvis'/></sensors><frames>"
        "<frame index='0' type='normal'><sensorOrientation>1 0 0</sensorOrientation></frame>"
        "</frames></subject></mvnx>")
    with pytest.raises(MotionFileError, match="sensorOrientation has 3 values, expected 4"):
        read_mvnx(tmp_path / "c.mvnx")


def test_dot_missing_columns(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("sep=,\nOutputRate:,60Hz\n\nPacketCounter,SampleTimeFine,Quat_W,Quat_X,Quat_Y,Quat_Z\n1,2,1,0,0,0\n")
    with pytest.raises(MotionFileError, match="missing the column.*FreeAcc_X"):
        read_xsens_dot(path)


@pytest.mark.data
def test_detect_formats_on_real_files(xsens):
    found = {p.relative_to(xsens).as_posix(): detect_xsens_format(p) for p in sorted(xsens.rglob("*")) if p.is_file()}
    assert found["mtx_skinematics/data_xsens.txt"] == "mtmanager"
    assert found["neura_sparse_static/S01-Trial-Static-1-000_00B40C44.txt"] == "mtmanager"  # no header
    assert found["opensense/MT_012005D6_009-001_00B421EF.txt"] == "mtmanager"
    assert found["mvnx/test_mocap.mvnx"] == "mvnx"
    assert sum(v == "xsens_dot" for v in found.values()) == 5
    assert sum(v == "mtmanager" for v in found.values()) == 11 + 11 + 3 + 8
    for other in ("neura_sparse_walk/data-list.csv", "neura_sparse_walk/S02-Trial-Walk-1-Pelvis.csv",
                  "neura_sparse_walk/S02-Calib-SensorW2V.txt", "neura_sparse_walk/S02-Trial-Walk-1-vicon.c3d",
                  "mtdata2/1/output.bin"):
        assert found[other] is None, other


def test_detect_on_synthetic_files(tmp_path):
    (tmp_path / "e.txt").write_text("")
    (tmp_path / "n.csv").write_text("a,b\n1,2\n")
    assert detect_xsens_format(tmp_path / "e.txt") is None
    assert detect_xsens_format(tmp_path / "n.csv") is None
    assert detect_xsens_format(tmp_path / "missing.txt") is None
    assert detect_xsens_format(tmp_path) is None


@pytest.mark.parametrize("label, place", [("Pelvis", "hip"), ("LeftForeArm", "left_lower_arm"),
                                          ("RightUpperLeg", "right_upper_leg"), ("R_LowLeg", "right_lower_leg"),
                                          ("LTibia", "left_lower_leg"), ("RightShoulder", "right_shoulder"),
                                          ("Head", "head")])
def test_body_place_names(label, place):
    assert body_place(label) == place
