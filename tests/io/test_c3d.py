"""C3D reading and writing, on the real files in ../shared/data and on damaged copies."""

from __future__ import annotations

import numpy as np
import pytest

from app.core.motion import MarkerMotion, Provenance
from app.io.c3d.file import read_c3d, read_c3d_header, write_c3d
from app.io.c3d.labels import clean_labels
from app.io.errors import MotionFileError

HDM05_MARKERS = ("LFHD RFHD LBHD RBHD C7 T10 CLAV STRN RBAC LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO RUPA RELB RFRM "
                 "RWRA RWRB RFIN LFWT RFWT LBWT RBWT LTHI LKNE LSHN LANK LHEE LTOE LMT5 RTHI RKNE RSHN RANK RHEE "
                 "RTOE RMT5").split()
HDM_STYLE = ["hdm05/c3d/HDM_bd_05-01_01_120.c3d", "hdm05/c3d/HDM_mm_01-02_03_120.c3d",
             "hdm05/c3d/HDM_dg_06-03_03_120.c3d", "cmu/85_02.c3d", "cmu/85_12.c3d", "cmu/135_02.c3d"]
OTHER_POINT_FILES = ["c3d_misc/Vicon.c3d", "c3d_misc/Qualisys.c3d", "c3d_misc/BTS.c3d", "c3d_misc/Optotrak.c3d",
                     "c3d_misc/FP_Type1.c3d", "c3d_misc/03_rolling.c3d", "c3d_misc/LShoulderFlexExt.c3d",
                     "xsens/neura_sparse_walk/S02-Trial-Walk-1-vicon.c3d"]
NO_POINT_FILES = {"c3d_misc/Kistler.c3d": "analog", "c3d_misc/C3DRotationExample.c3d": "rotation",
                  "c3d_misc/LeftFoot-marche01.c3d": "analog"}
DG = "hdm05/c3d/HDM_dg_06-03_03_120.c3d"


def body_size(motion: MarkerMotion) -> float:
    """Median over frames of the largest extent of the marker cloud, metres."""
    seen = motion.positions[(~motion.gaps).sum(axis=1) >= 3]  # frames with at least 3 markers
    extent = np.nanmax(seen, axis=1) - np.nanmin(seen, axis=1)  # (T', 3)
    return float(np.median(extent.max(axis=1)))


@pytest.mark.parametrize("name", HDM_STYLE + OTHER_POINT_FILES)
def test_every_point_file_loads_in_metres(shared_data, name):
    motion = read_c3d(shared_data / name)
    assert motion.units == "m" and motion.n_frames > 0 and motion.n_markers > 0
    assert motion.positions.shape == (motion.n_frames, len(motion.labels), 3)
    assert len(set(motion.labels)) == len(motion.labels)
    assert motion.rate > 0 and motion.provenance.format == "c3d"
    finite = np.isfinite(motion.positions).all(axis=2).mean()
    assert finite > 0.4, f"only {finite:.0%} of marker-frames are present"
    # a person (or a person with a box) is 0.3 to 3 m across, whatever unit the file used
    assert 0.3 < body_size(motion) < 3.0
    assert not np.any(np.all(motion.positions == 0, axis=2)), "exact zeros must have become gaps"
    header = read_c3d_header(shared_data / name)
    assert header["labels"] == motion.labels and header["frames"] == motion.n_frames
    assert header["first_frame"] == motion.first_frame and header["rate"] == motion.rate


@pytest.mark.parametrize("name", HDM_STYLE)
def test_hdm05_markers_present_without_prefix(shared_data, name):
    motion = read_c3d(shared_data / name)
    assert set(HDM05_MARKERS) <= set(motion.labels)
    assert motion.provenance.subject in {"Bastian", "meinard", "Daniel", "Male", "male"}
    assert all(":" in raw for raw in motion.provenance.details["raw_labels"] if not raw.startswith("*"))


def test_hdm_dg_take_facts(shared_data):
    motion = read_c3d(shared_data / DG)
    assert (motion.n_frames, motion.rate, motion.first_frame) == (202, 120.0, 2924)
    assert motion.provenance.details["first_frame"] == 2924
    assert motion.provenance.subject == "Daniel"
    assert motion.labels[:4] == ("*0", "*1", "*2", "LFHD")
    assert not motion.gaps[:, 3:].any()
    header = read_c3d_header(shared_data / DG)
    assert (header["frames"], header["rate"], header["units"], header["first_frame"]) == (202, 120.0, "mm", 2924)


def test_qualisys_zeros_become_gaps(shared_data):
    import ezc3d

    path = shared_data / "c3d_misc/03_rolling.c3d"
    motion = read_c3d(path)
    assert (motion.rate, motion.first_frame) == (175.0, 1367)
    assert 0.20 < motion.gaps.mean() < 0.26
    raw = ezc3d.c3d(str(path))["data"]["points"][:3]  # (3, M, T) millimetres
    np.testing.assert_array_equal(motion.gaps, np.all(raw == 0, axis=0).T)
    valid = ~motion.gaps
    np.testing.assert_allclose(motion.positions[valid], np.transpose(raw, (2, 1, 0))[valid] / 1000.0)


def test_negative_residuals_become_gaps_and_analog_is_ignored(shared_data):
    motion = read_c3d(shared_data / "c3d_misc/Vicon.c3d")  # 51 points + 38 EMG/analog channels
    assert motion.n_markers == 51 and 0.0 < motion.gaps.mean() < 0.05
    assert "ASISr" in motion.labels and "gauche_ext" in motion.labels
    assert "Daphnee" in motion.provenance.subject
    assert "analog" in motion.provenance.details["other_content"]


def test_metre_file_has_the_same_scale_as_millimetre_files(shared_data):
    metres = read_c3d(shared_data / "c3d_misc/FP_Type1.c3d")
    millimetres = read_c3d(shared_data / "c3d_misc/BTS.c3d")  # the same BTS marker set, stored in mm
    assert metres.provenance.details["file_units"] == "m"
    assert millimetres.provenance.details["file_units"] == "mm"
    assert 0.5 < body_size(metres) / body_size(millimetres) < 2.0


def test_header_stops_short_of_declared_frames_is_flagged(shared_data):
    motion = read_c3d(shared_data / "c3d_misc/Optotrak.c3d")  # declares 1149 frames, holds 29 whole ones
    assert motion.n_frames == 29 and motion.provenance.details["declared_frames"] == 1149


@pytest.mark.parametrize("name", sorted(NO_POINT_FILES))
def test_files_without_points_say_so(shared_data, name):
    with pytest.raises(MotionFileError) as info:
        read_c3d(shared_data / name)
    message = str(info.value)
    assert name.split("/")[-1] in message and "no 3D marker points" in message
    assert NO_POINT_FILES[name] in message


@pytest.mark.parametrize("cut", [0, 10, 300, 600, 3000, 5000, 50_001, 146_000])
def test_truncated_copies_are_rejected(shared_data, tmp_path, cut):
    data = (shared_data / DG).read_bytes()
    assert cut < len(data)
    target = tmp_path / f"cut_{cut}.c3d"
    target.write_bytes(data[:cut])
    with pytest.raises(MotionFileError) as info:
        read_c3d(target)
    assert target.name in str(info.value)
    with pytest.raises(MotionFileError):
        read_c3d_header(target)


def test_truncation_message_counts_frames(shared_data, tmp_path):
    data = (shared_data / DG).read_bytes()
    target = tmp_path / "short.c3d"
    target.write_bytes(data[: len(data) // 2 + 3])
    with pytest.raises(MotionFileError, match=r"truncated.*declares 202 frames"):
        read_c3d(target)


def test_damaged_parameter_records_are_rejected(shared_data, tmp_path):
    data = bytearray((shared_data / DG).read_bytes())
    # SUBJECTS:IS_STATIC claims 179 dimensions (byte 660); ezc3d itself segfaults on this file
    assert data[660] == 0
    data[660] = 179
    target = tmp_path / "damaged.c3d"
    target.write_bytes(bytes(data))
    with pytest.raises(MotionFileError, match="parameter section"):
        read_c3d(target)


@pytest.mark.parametrize("content", [b"", b"hello, this is not motion data\n" * 40,
                                     bytes(range(256)) * 8, b"\x02\x50" + b"\xff" * 2000])
def test_garbage_is_rejected_with_the_file_name(tmp_path, content):
    target = tmp_path / "garbage.c3d"
    target.write_bytes(content)
    with pytest.raises(MotionFileError) as info:
        read_c3d(target)
    assert "garbage.c3d" in str(info.value)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(MotionFileError, match="does not exist"):
        read_c3d(tmp_path / "nope.c3d")
    with pytest.raises(MotionFileError, match="folder"):
        read_c3d(tmp_path)


def test_header_does_not_need_ezc3d(shared_data, monkeypatch):
    import ezc3d

    def refuse(*args, **kwargs):
        raise AssertionError("read_c3d_header must not read the frames through ezc3d")

    monkeypatch.setattr(ezc3d, "c3d", refuse)
    header = read_c3d_header(shared_data / "hdm05/c3d/HDM_bd_05-01_01_120.c3d")
    assert (header["frames"], header["rate"], header["first_frame"]) == (5920, 120.0, 0)
    assert set(HDM05_MARKERS) <= set(header["labels"]) and header["subjects"] == ("Bastian",)


def test_label_rules():
    raw = ["", "*1", "A:LFHD", "B:LFHD", "B:RFHD", "C7", "C7", "Sub:"]
    assert clean_labels(raw) == ("*0", "*1", "A:LFHD", "B:LFHD", "RFHD", "C7", "C7#2", "Sub:")


def _synthetic(units="m") -> MarkerMotion:
    rng = np.random.default_rng(7)
    pos = rng.normal(scale=0.5, size=(40, 4, 3)) + np.array([0.0, 0.0, 1.0])
    pos[3:9, 1] = np.nan
    pos[0, 3] = np.nan
    motion = MarkerMotion(pos, ("LFHD", "RFHD", "*2", "C7"), 100.0,
                          Provenance("synthetic", "test", subject="Tester"), first_frame=123)
    return motion.in_units(units)


@pytest.mark.parametrize("units", ["mm", "cm", "m"])
def test_round_trip_with_gaps(tmp_path, units):
    original = _synthetic()
    path = write_c3d(original.in_units("cm"), tmp_path / f"synthetic_{units}.c3d", units=units)
    back = read_c3d(path)
    assert back.labels == original.labels and back.rate == original.rate and back.first_frame == 123
    assert back.provenance.subject == "Tester" and back.provenance.details["file_units"] == units
    np.testing.assert_array_equal(back.gaps, original.gaps)
    np.testing.assert_allclose(back.positions, original.positions, rtol=1e-6, atol=1e-7, equal_nan=True)
    assert read_c3d_header(path)["units"] == units


def test_round_trip_of_a_real_take(shared_data, tmp_path):
    original = read_c3d(shared_data / DG)
    back = read_c3d(write_c3d(original, tmp_path / "copy.c3d"))
    assert back.labels == original.labels and back.first_frame == 2924
    np.testing.assert_allclose(back.positions, original.positions, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_write_keeps_the_given_name_and_reports_failures(tmp_path):
    path = write_c3d(_synthetic(), tmp_path / "no_extension")
    assert path.exists() and read_c3d(path).n_frames == 40
    assert [p.name for p in tmp_path.iterdir()] == ["no_extension"]
    with pytest.raises(MotionFileError) as info:
        write_c3d(_synthetic(), tmp_path / "missing_dir" / "x.c3d")
    assert "x.c3d" in str(info.value)
    with pytest.raises(ValueError):
        write_c3d(_synthetic(), tmp_path / "bad.c3d", units="inch")


@pytest.mark.parametrize("cut", [160_980, 399_618, 470_000])
def test_a_rotation_file_cut_short_is_refused_before_ezc3d_reads_it(shared_data, tmp_path, cut):
    """ezc3d reads rotations past the end of the file and aborts the process (fuzz seed 2026,
    C3DRotationExample cut short): the layout check must refuse it first, naming where the data ends."""
    from app.io.c3d.binary import inspect_c3d
    data = (shared_data / "c3d_misc" / "C3DRotationExample.c3d").read_bytes()
    short = tmp_path / "short.c3d"
    short.write_bytes(data[:cut])
    with pytest.raises(MotionFileError, match=r"21 rotations end at byte 488080, beyond its \d+ bytes") as err:
        inspect_c3d(short)
    assert "short.c3d" in str(err.value)
    inspect_c3d(shared_data / "c3d_misc" / "C3DRotationExample.c3d")  # the whole file still passes
