"""MT Manager text exports: every real file loads, values, conventions, counters, errors."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from app.core.rotations import rotate_inverse
from app.io.errors import MotionFileError
from app.io.xsens.mtmanager import UnknownRateError, read_mtmanager
from app.io.xsens.table import COUNTER_MODULUS

MT_FOLDERS = ("neura_sparse_walk", "neura_sparse_static", "mtx_skinematics", "opensense")
HEADERLESS = ("S01-Trial-Static-1-000_00B40C44.txt", "S01-Trial-Static-1-000_00B40C47.txt")
G = np.array([0.0, 0.0, 9.81])


def mt_files(root):
    return sorted(p for folder in MT_FOLDERS for p in (root / "xsens" / folder).glob("*.txt")
                  if "Calib" not in p.name)


def _relative_names():
    # Parametrisation happens at collection, before fixtures exist: resolve the folder the
    # way tests/conftest.py's shared_data_dir() does (the fixture still skips when absent).
    root = Path(os.environ.get("XMODAL_SHARED_DATA", Path(__file__).resolve().parents[2].parent / "shared" / "data"))
    return [str(p.relative_to(root / "xsens")) for p in mt_files(root)] if root.is_dir() else ["(no data)"]


def _first_row(path):
    """The first data row as {column: text}, parsed independently of the reader."""
    lines = path.read_text(encoding="utf-8").splitlines()
    k = next(i for i, line in enumerate(lines) if "Counter" in line)
    sep = "\t" if "\t" in lines[k] else ","
    return dict(zip([c.strip() for c in lines[k].split(sep)], [v.strip() for v in lines[k + 1].split(sep)]))


def gravity_angle_deg(track):
    """(T,) angle between the measured acc and q̄[(0, 0, 9.81)]."""
    expected = rotate_inverse(track.quat, G)
    cos = np.sum(expected * track.acc, axis=1) / (np.linalg.norm(expected, axis=1) * np.linalg.norm(track.acc, axis=1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


@pytest.fixture
def xsens(shared_data):
    return shared_data / "xsens"


@pytest.mark.data
@pytest.mark.parametrize("relative", _relative_names())
def test_every_mtmanager_export_loads_with_its_first_row(shared_data, relative):
    path = shared_data / "xsens" / relative
    rate = 100.0 if path.name in HEADERLESS else None
    recording = read_mtmanager(path, rate=rate)
    track = recording.sensors[0]
    row = _first_row(path)
    assert recording.provenance.format == "mtmanager"
    assert track.n_frames > 300
    np.testing.assert_allclose(track.acc[0], [float(row[c]) for c in ("Acc_X", "Acc_Y", "Acc_Z")])
    counter_col = "PacketCounter" if "PacketCounter" in row else "Counter"
    assert track.counter[0] == int(row[counter_col])
    if "Gyr_X" in row:
        np.testing.assert_allclose(track.gyr[0], [float(row[c]) for c in ("Gyr_X", "Gyr_Y", "Gyr_Z")])
    for names in (("Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"), ("Quat_w", "Quat_x", "Quat_y", "Quat_z")):
        if names[0] in row:
            np.testing.assert_allclose(track.quat[0], [float(row[c]) for c in names])
    if "Latitude" in row:
        assert not track.has_orientation
    else:
        norms = np.linalg.norm(track.quat, axis=1)
        np.testing.assert_allclose(norms, 1.0, atol=1e-5)
        # sensor -> global: at rest the accelerometer reads q̄[g].  Quiet = |acc| close to g
        # and, where a gyro is recorded, hardly turning (|acc| ≈ g alone also happens mid-swing).
        quiet = np.abs(np.linalg.norm(track.acc, axis=1) - 9.81) < 0.2
        if np.isfinite(track.gyr).all():
            quiet &= np.linalg.norm(track.gyr, axis=1) < 0.1
        assert quiet.sum() > 20
        assert np.median(gravity_angle_deg(track)[quiet]) < 3.0
    assert np.isfinite(track.acc).all()
    assert recording.provenance.details["dropped_samples"] == 0


@pytest.mark.data
def test_rates_and_device_ids(xsens):
    walk = read_mtmanager(xsens / "neura_sparse_walk" / "S02-Trial-Walk-1-000_00B40B91.txt")
    assert (walk.rate, walk.sensors[0].device_id, walk.sensors[0].name) == (100.0, "00B40B91", "00B40B91")
    assert walk.n_frames == 2503
    legacy = read_mtmanager(xsens / "mtx_skinematics" / "data_xsens.txt")
    assert legacy.rate == 50.0 and legacy.provenance.details["generation"] == "legacy MTx"
    assert read_mtmanager(xsens / "mtx_skinematics" / "walking_xsens_lowerLeg.txt").rate == 120.0
    opensense = read_mtmanager(xsens / "opensense" / "MT_012005D6_009-001_00B421EF.txt", name="pelvis")
    assert opensense.sensors[0].name == "pelvis" and opensense.sensors[0].device_id == "00B421EF"
    assert opensense.provenance.details["orientation"] == "rotation matrix"


@pytest.mark.data
def test_headerless_file_needs_a_rate(xsens):
    path = xsens / "neura_sparse_static" / HEADERLESS[0]
    with pytest.raises(UnknownRateError, match="rate is unknown.*rate=100.0"):
        read_mtmanager(path)
    assert read_mtmanager(path, rate=100.0).provenance.details["rate_source"] == "argument"


@pytest.mark.data
def test_static_trial_gravity_matches_orientation(xsens):
    for path in sorted((xsens / "neura_sparse_static").glob("*.txt")):
        track = read_mtmanager(path, rate=100.0).sensors[0]
        np.testing.assert_allclose(np.linalg.norm(track.acc, axis=1), 9.81, atol=0.35)
        assert gravity_angle_deg(track).max() < 3.0, path.name


@pytest.mark.data
def test_rotation_matrix_is_sensor_to_global(xsens):
    """Mat[i][j] is row i, column j; the transposed reading would fail the gravity check."""
    track = read_mtmanager(xsens / "opensense" / "MT_012005D6_009-001_00B421EF.txt").sensors[0]
    angles = gravity_angle_deg(track)[:100]  # the take starts at rest
    assert np.median(angles) < 1.0
    flipped = track.quat * np.array([1, -1, -1, -1])
    assert np.median(gravity_angle_deg(replace(track, quat=flipped))[:100]) > 20


def _write_synthetic(path, counters, header=True, sep="\t", stf=None):
    lines = ["// Start Time: Unknown", "// Update Rate: 100.0Hz"] if header else []
    cols = ["PacketCounter", "SampleTimeFine", "Acc_X", "Acc_Y", "Acc_Z", "Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"]
    lines.append(sep.join(cols))
    for k, c in enumerate(counters):
        t = "" if stf is None else str(stf[k])
        lines.append(sep.join([str(c), t, f"{k}.5", "0", "9.81", "1", "0", "0", "0"]))
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    return path


def test_counter_wrap_and_gap_become_nan_rows(tmp_path):
    # 65534, 65535, [0 missing], 1, [2, 3 missing], 4, 4 (repeated)
    raw = [65534, 65535, 1, 4, 4]
    path = _write_synthetic(tmp_path / "wrap_00B40B91.txt", raw)
    recording = read_mtmanager(path)
    track = recording.sensors[0]
    assert track.n_frames == 7
    np.testing.assert_array_equal(track.counter, 65534 + np.arange(7))
    assert recording.provenance.details["dropped_samples"] == 3
    assert recording.provenance.details["repeated_samples"] == 1
    np.testing.assert_array_equal(np.isnan(track.acc[:, 0]), [False, False, True, False, True, True, False])
    np.testing.assert_allclose(track.acc[[0, 1, 3, 6], 0], [0.5, 1.5, 2.5, 3.5])
    assert np.isnan(track.quat[2]).all() and track.device_id == "00B40B91"


def test_rate_from_sample_time_fine(tmp_path):
    stf = [1000 + 100 * k for k in (0, 1, 2, 4)]  # 10 kHz ticks, 100 per sample
    path = _write_synthetic(tmp_path / "nohdr.csv", [10, 11, 12, 14], header=False, sep=",", stf=stf)
    recording = read_mtmanager(path)
    assert recording.rate == pytest.approx(100.0)
    assert recording.provenance.details["rate_source"] == "SampleTimeFine"


@pytest.mark.parametrize("content, message", [
    ("", "is empty"),
    ("\n\n", "is empty"),
    ("time,x,y\n1,2,3\n", "not an Xsens MT Manager export"),
    ("// Update Rate: 100.0Hz\nPacketCounter\tGyr_X\tGyr_Y\tGyr_Z\n1\t0\t0\t0\n", "missing the column.*Acc_X"),
    ("// Update Rate: 100.0Hz\nPacketCounter,Acc_X,Acc_Y,Acc_Z\n1,0,0,9.8\n2,0,abc,9.8\n3,0,0,9.8\n",
     "line 4, column Acc_Y: 'abc' is not a number"),
    ("// Update Rate: 100.0Hz\nPacketCounter,Acc_X,Acc_Y,Acc_Z\n", "no samples"),
    ("// Update Rate: 100.0Hz\nPacketCounter,Acc_X,Acc_Y,Acc_Z\n5,0,0,9.8\n3,0,0,9.8\n", "goes back from 5 to 3"),
])
def test_bad_files_raise_motion_file_error(tmp_path, content, message):
    path = tmp_path / "bad.txt"
    path.write_text(content)
    with pytest.raises(MotionFileError, match=message) as info:
        read_mtmanager(path)
    assert str(path) in str(info.value)


def test_counter_modulus_is_16_bit():
    assert COUNTER_MODULUS == 2 ** 16
