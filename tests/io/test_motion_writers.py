"""AMC, ASF and BVH writers: read back by xmodal's own readers and by the ``bvh`` package from PyPI."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.dof_motion import DofMotion
from app.io.acclaim.amc import load_amc, read_amc
from app.io.acclaim.amc_values import parse_amc
from app.io.acclaim.amc_writer import write_amc
from app.io.acclaim.asf import ASF_TO_ZUP, read_asf
from app.io.acclaim.asf_writer import write_asf
from app.io.acclaim.text import read_latin1
from app.io.bvh.writer import ORDER, node_order, write_bvh


@pytest.fixture(scope="module")
def hdm05(shared_data):
    """The HDM05 C3D/AMC pair's skeleton motion (actor dg) and its raw AMC values."""
    asf, amc = shared_data / "hdm05" / "asf" / "HDM_dg.asf", shared_data / "hdm05" / "amc" / "HDM_dg_06-03_03_120.amc"
    skeleton = read_asf(asf)
    raw = parse_amc(amc, read_latin1(amc, "AMC"), skeleton)
    return skeleton, raw, read_amc(amc, skeleton)


def dof_motion_of(skeleton, raw, rate=120.0) -> DofMotion:
    """The DofMotion of raw AMC values: root translation and rotation as the reader makes them, angles as given."""
    from app.io.acclaim.amc import _root_motion

    positions, rotations = _root_motion(raw.values[0], skeleton.dofs[0], np.pi / 180, skeleton.provenance.details)
    angles = [None] + [np.radians(v) if v.shape[1] else None for v in raw.values[1:]]
    return DofMotion(skeleton, positions, rotations, angles, rate)


def test_asf_round_trip_gives_the_same_skeleton(hdm05, tmp_path):
    skeleton = hdm05[0]
    back = read_asf(write_asf(tmp_path / "out.asf", skeleton))
    assert back.names == skeleton.names and back.dofs == skeleton.dofs
    np.testing.assert_array_equal(back.parents, skeleton.parents)
    np.testing.assert_allclose(back.lengths, skeleton.lengths, atol=1e-9)
    np.testing.assert_allclose(back.directions, skeleton.directions, atol=1e-9)
    dots = np.abs(np.sum(back.axes * skeleton.axes, axis=1))  # q and -q are one rotation
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)
    assert back.provenance.details["limits"] == skeleton.provenance.details["limits"]
    np.testing.assert_allclose(back.provenance.details["root_position_m"],
                               skeleton.provenance.details["root_position_m"], atol=1e-12)


def test_amc_round_trip_through_xmodals_reader_to_a_microdegree(hdm05, tmp_path):
    skeleton, raw, original = hdm05
    motion = dof_motion_of(skeleton, raw, rate=100.0)
    asf = write_asf(tmp_path / "take.asf", skeleton)
    path = write_amc(tmp_path / "take.amc", motion, asf_name="take.asf")
    back_raw = parse_amc(path, read_latin1(path, "AMC"), skeleton)
    assert back_raw.n_frames == raw.n_frames == motion.n_frames
    for b, (written, read) in enumerate(zip(raw.values, back_raw.values)):
        np.testing.assert_allclose(read, written, atol=1e-6, err_msg=skeleton.names[b])  # degrees (root: also units)
    back = load_amc(path, asf)  # with the ASF written for it
    assert back.rate == 100.0  # from the rate comment (AMC has no rate field; the reader's default is 120 Hz)
    np.testing.assert_allclose(back.joint_positions, original.joint_positions, atol=1e-7)


def test_amc_of_reconstructed_rotations_reproduces_their_positions(hdm05, tmp_path):
    """A pose given as per-bone rotations (what the reconstruction outputs) is decomposed into the ASF's dofs."""
    from app.core.reconstruction.pose import local_rotations

    skeleton, _raw, original = hdm05
    local = local_rotations(original)
    motion = DofMotion.from_rotations(skeleton, original.joint_positions[:, 0], local, original.rate)
    path = write_amc(tmp_path / "rec.amc", motion)
    back = read_amc(path, skeleton)
    assert back.rate == original.rate
    np.testing.assert_allclose(back.joint_positions, original.joint_positions, atol=1e-6)


def test_dof_motion_rejects_angles_of_the_wrong_shape(hdm05):
    skeleton, raw, _ = hdm05
    motion = dof_motion_of(skeleton, raw)
    angles = list(motion.angles)
    b = next(i for i, a in enumerate(angles) if a is not None)
    angles[b] = angles[b][:, :1] if angles[b].shape[1] > 1 else np.zeros((motion.n_frames, 2))
    with pytest.raises(ValueError, match=skeleton.names[b]):
        DofMotion(skeleton, motion.root_positions, motion.root_rotations, angles, 120.0)


# --- BVH, through the `bvh` package (PyPI): the [test] extra installs it --------------------------------------------

def _bvh_module():
    return pytest.importorskip("bvh", reason="the `bvh` package (pip install bvh, in the [test] extra) parses the "
                                             "written BVH back")


def _bvh_forward_kinematics(mocap, frame: int) -> dict:
    """Joint name -> world position of its node, and name + '/end' -> its End Site, as BVH readers compute them.

    The BVH definition: a node's world rotation is its parent's times the product of its channel rotations in the
    order listed (intrinsic); its position is the parent's position plus the parent's rotation of its OFFSET.
    """
    out = {}

    def visit(node, position, rotation):
        name = node.value[1]
        channels = mocap.joint_channels(name)
        values = mocap.frame_joint_channels(frame, name, channels)
        offset = np.array(mocap.joint_offset(name))
        here = position + rotation.apply(offset)
        if "Xposition" in channels:
            here = position + np.array([values[channels.index(f"{a}position")] for a in "XYZ"])
        rot_channels = [c for c in channels if c.endswith("rotation")]
        order = "".join(c[0] for c in rot_channels)
        local = Rotation.from_euler(order, [values[channels.index(c)] for c in rot_channels], degrees=True)
        world = rotation * local
        out[name] = here
        for child in node.filter("JOINT"):
            visit(child, here, world)
        for end in node.filter("End"):
            out[name + "/end"] = here + world.apply(np.array([float(v) for v in end["OFFSET"]]))

    visit(next(mocap.root.filter("ROOT")), np.zeros(3), Rotation.identity())
    return out


def test_bvh_is_parsed_back_by_the_bvh_package_with_the_same_angles(hdm05, tmp_path):
    bvh = _bvh_module()
    skeleton, raw, _ = hdm05
    motion = dof_motion_of(skeleton, raw)
    from app.io.bvh.writer import channel_values

    path = write_bvh(tmp_path / "take.bvh", motion)
    mocap = bvh.Bvh(path.read_text())
    assert mocap.nframes == motion.n_frames
    assert mocap.frame_time == pytest.approx(1 / 120, abs=1e-8)
    assert mocap.get_joints_names() == [skeleton.names[b] for b in node_order(skeleton)]
    expected = channel_values(motion)
    rotations = [f"{a}rotation" for a in ORDER]
    for b, name in enumerate(skeleton.names):
        channels = mocap.joint_channels(name)
        assert channels[-3:] == rotations
        got = np.array(mocap.frames_joint_channels(name, rotations))
        np.testing.assert_allclose(got, expected[:, 3 + 3 * b:6 + 3 * b], atol=1e-6, err_msg=name)
    # the angles are the bones' rotations: composing them gives back each bone's dof rotation in global axes
    lfemur = skeleton.index("lfemur")
    got = Rotation.from_euler(ORDER, np.array(mocap.frames_joint_channels("lfemur", rotations)), degrees=True)
    axis = Rotation.from_quat(skeleton.axes[lfemur], scalar_first=True)
    dof = Rotation.from_euler("xyz", np.radians(raw.values[lfemur]))
    want = ASF_TO_ZUP.inv() * axis * dof * axis.inv() * ASF_TO_ZUP
    assert np.allclose(np.abs(np.sum(got.as_quat() * want.as_quat(), axis=1)), 1.0, atol=1e-9)


def test_bvh_round_trip_reproduces_the_forward_kinematics_joint_positions(hdm05, tmp_path):
    bvh = _bvh_module()
    skeleton, raw, original = hdm05
    path = write_bvh(tmp_path / "take.bvh", dof_motion_of(skeleton, raw))
    mocap = bvh.Bvh(path.read_text())
    children = {b: [c for c in range(skeleton.n_bones) if skeleton.parents[c] == b] for b in range(skeleton.n_bones)}
    for frame in (0, original.n_frames // 2, original.n_frames - 1):
        nodes = _bvh_forward_kinematics(mocap, frame)
        for b, name in enumerate(skeleton.names):
            # ASF joint b is the distal end of bone b: where its children's nodes start, or its End Site
            end = nodes[skeleton.names[children[b][0]]] if children[b] else nodes[name + "/end"]
            want = ASF_TO_ZUP.inv().apply(np.array(original.joint_positions[frame, b])) * 100.0  # Y up, cm
            np.testing.assert_allclose(end, want, atol=1e-4, err_msg=f"{name}, frame {frame}")
