"""The reconstruction's output set: the joint centres as C3D points read back by xmodal's own C3D reader, every
file written at once with the record of where the result came from, and that record found again."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.core.dof_motion import DofMotion
from app.io.acclaim.amc import read_amc
from app.io.acclaim.asf import read_asf
from app.io.c3d.file import read_c3d
from app.io.reconstruction_output import ResultSource, joint_centres, result_source, write_reconstruction


@pytest.fixture(scope="module")
def motion(shared_data) -> DofMotion:
    """Ten frames of HDM05 actor dg's take as dof values (the writers' input)."""
    from tests.io.test_motion_writers import dof_motion_of  # the AMC writer tests' helper
    from app.io.acclaim.amc_values import parse_amc
    from app.io.acclaim.text import read_latin1

    skeleton = read_asf(shared_data / "hdm05" / "asf" / "HDM_dg.asf")
    amc = shared_data / "hdm05" / "amc" / "HDM_dg_06-03_03_120.amc"
    raw = parse_amc(amc, read_latin1(amc, "AMC"), skeleton)
    full = dof_motion_of(skeleton, raw, rate=100.0)
    return DofMotion(skeleton, full.root_positions[:10], full.root_rotations[:10],
                     [None if a is None else a[:10] for a in full.angles], 100.0)


def test_joint_centres_are_the_forward_kinematics_of_every_bone(motion):
    points = joint_centres(motion)
    joints, _ = motion.forward()
    assert points.labels == motion.skeleton.names and points.rate == 100.0
    np.testing.assert_array_equal(points.positions, joints)


def test_the_output_set_reads_back_and_names_its_source(motion, tmp_path):
    out = tmp_path / "result" / "take"
    source = ResultSource(recording=str(tmp_path / "rec"), library=str(tmp_path / "lib"), rate=100.0,
                          motion=str(out.with_suffix(".amc")))
    written = write_reconstruction(out, motion, source)
    assert [p.name for p in written] == ["take.asf", "take.amc", "take.bvh", "take.c3d", "take.reconstruction.json"]
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporary left behind
    markers = read_c3d(out.with_suffix(".c3d"))
    joints, _ = motion.forward()
    assert markers.labels == motion.skeleton.names and markers.rate == 100.0 and markers.n_frames == 10
    np.testing.assert_allclose(markers.positions, joints, atol=1e-5)  # float32 millimetres
    amc = read_amc(out.with_suffix(".amc"), read_asf(out.with_suffix(".asf")))
    np.testing.assert_allclose(amc.joint_positions, joints, atol=1e-6)
    for opened in (out.with_suffix(".bvh"), out.with_suffix(".amc"), out.with_suffix(".c3d"), out.parent):
        assert result_source(opened) == source


def test_a_damaged_or_missing_record_is_no_source(motion, tmp_path):
    out = tmp_path / "take"
    write_reconstruction(out, motion)  # no record
    assert result_source(out.with_suffix(".bvh")) is None
    record = tmp_path / "take.reconstruction.json"
    record.write_text("{not json")
    assert result_source(out.with_suffix(".amc")) is None
    record.write_text(json.dumps({"format": 99, "recording": "x"}))
    assert result_source(out.with_suffix(".amc")) is None
