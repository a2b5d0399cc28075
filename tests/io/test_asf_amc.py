"""ASF/AMC reading: a hand-written CMU-style pair, errors, and the HDM05 data."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.kinematics import forward_kinematics
from app.io.acclaim.amc import find_skeleton, guess_rate, load_amc, read_amc
from app.io.acclaim.asf import ASF_TO_ZUP, metres_per_unit, read_asf
from app.io.errors import MotionFileError

UNIT = 0.0254 / 0.45  # metres per ASF unit for ":units length 0.45"

CMU_ASF = """\
# AST/ASF file generated using VICON BodyLanguage
:version 1.10
:name VICON
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   .ast/.asf automatically generated from VICON data
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lhipjoint
     direction 1 0 0
     length 2
     axis 0 0 0  XYZ
  end
  begin
     id 2
     name lfemur
     direction 0 -1 0
     length 10
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
:hierarchy
  begin
    root lhipjoint
    lhipjoint lfemur
  end
"""

CMU_AMC = """\
#!OML:ASF F:\\VICON\\USERDATA\\INSTALL\\rory3\\rory3.ASF
:FULLY-SPECIFIED
:DEGREES
1
root 0 18 0 0 0 0
lfemur 0 0 0
2
root 1 18 2 0 90 0
lfemur 0 0 0
3
root 0 18 0 0 0 0
lfemur 90 0 0
"""


@pytest.fixture
def cmu(tmp_path):
    """A CMU-style ``35.asf`` and ``35_01.amc`` (CMU naming) in tmp_path."""
    (tmp_path / "35.asf").write_text(CMU_ASF, encoding="latin-1")
    (tmp_path / "35_01.amc").write_text(CMU_AMC, encoding="latin-1")
    return tmp_path


def zup(asf_xyz) -> np.ndarray:
    return ASF_TO_ZUP.apply(np.asarray(asf_xyz, float) * UNIT)


def test_cmu_style_skeleton_is_in_metres_and_z_up(cmu):
    skeleton = read_asf(cmu / "35.asf")
    assert skeleton.names == ("root", "lhipjoint", "lfemur")
    assert list(skeleton.parents) == [-1, 0, 1]
    assert skeleton.dofs == (("tx", "ty", "tz", "rx", "ry", "rz"), (), ("rx", "ry", "rz"))
    np.testing.assert_allclose(skeleton.lengths, [0, 2 * UNIT, 10 * UNIT])
    # ASF -y (down) becomes -z; ASF +x becomes +y.
    np.testing.assert_allclose(skeleton.directions[2], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(skeleton.directions[1], [0, 1, 0], atol=1e-12)
    assert skeleton.provenance.details["limits"]["lfemur"] == ((-160, 20), (-70, 70), (-60, 70))
    assert metres_per_unit(0.45) == pytest.approx(0.056444, abs=1e-6)


def test_cmu_style_motion_matches_hand_computed_joints(cmu):
    motion = load_amc(cmu / "35_01.amc")
    assert motion.n_frames == 3 and motion.rate == 120.0
    hip, knee = zup([2, 18, 0]), zup([2, 8, 0])
    np.testing.assert_allclose(motion.joint("root")[0], zup([0, 18, 0]), atol=1e-12)
    np.testing.assert_allclose(motion.joint("lhipjoint")[0], hip, atol=1e-12)
    np.testing.assert_allclose(motion.joint("lfemur")[0], knee, atol=1e-12)
    # Frame 2: root moved by (1, 0, 2) units and turned 90 deg about the ASF
    # vertical (y): the hip offset +x turns to -z.
    np.testing.assert_allclose(motion.joint("lhipjoint")[1], zup([1, 18, 0]), atol=1e-12)
    # Frame 3: femur rx = +90 deg about its axis frame's x, a = (cos 20, sin 20, 0)
    # in ASF axes.  Rodrigues at 90 deg: d' = a x d + a (a . d) for d = (0, -1, 0)
    # gives (-sin cos, -sin^2, -cos): backwards (ASF -z), as hip flexion is rx < 0.
    thigh = motion.joint("lfemur")[2] - motion.joint("lhipjoint")[2]
    s, c = np.sin(np.radians(20)), np.cos(np.radians(20))
    swung = zup([-10 * s * c, -10 * s * s, -10 * c])
    np.testing.assert_allclose(thigh, swung, atol=1e-12)
    assert np.linalg.norm(thigh) == pytest.approx(10 * UNIT)


def test_find_skeleton_naming_rules(tmp_path):
    (tmp_path / "asf").mkdir()
    (tmp_path / "cut" / "squat").mkdir(parents=True)
    (tmp_path / "asf" / "HDM_bd.asf").write_text(CMU_ASF)
    (tmp_path / "asf" / "35.asf").write_text(CMU_ASF)
    hdm = tmp_path / "cut" / "squat" / "HDM_bd_squat1Reps_001_120.amc"
    cmu = tmp_path / "cut" / "35_01.amc"
    assert find_skeleton(hdm) == (tmp_path / "asf" / "HDM_bd.asf").resolve()
    assert find_skeleton(cmu) == (tmp_path / "asf" / "35.asf").resolve()
    beside = tmp_path / "cut" / "walk.amc"
    (tmp_path / "cut" / "walk.asf").write_text(CMU_ASF)
    assert find_skeleton(beside) == tmp_path / "cut" / "walk.asf"
    with pytest.raises(MotionFileError, match="no ASF skeleton found.*other.asf") as err:
        find_skeleton(tmp_path / "cut" / "other.amc")
    assert "asf" in str(err.value) and "other.amc" in str(err.value)


def test_rate_from_hdm05_names_and_argument(cmu):
    assert guess_rate("HDM_bd_squat1Reps_001_120.amc") == 120.0
    assert guess_rate("HDM_bd_01-01_01_60.amc") == 60.0
    assert guess_rate("35_01.amc") == 120.0
    assert load_amc(cmu / "35_01.amc", rate=60).rate == 60.0


def test_irregular_frames_use_the_slow_path_with_the_same_result(cmu):
    skeleton = read_asf(cmu / "35.asf")
    regular = read_amc(cmu / "35_01.amc", skeleton)
    # A comment and a reordered frame force the line-by-line parser.
    irregular = CMU_AMC.replace("2\nroot 1 18 2 0 90 0\nlfemur 0 0 0\n",
                                "2 \n# comment\nlfemur 0 0 0\nroot 1 18 2 0 90 0\n")
    (cmu / "irregular.amc").write_text(irregular)
    slow = read_amc(cmu / "irregular.amc", skeleton)
    np.testing.assert_allclose(slow.joint_positions, regular.joint_positions)
    np.testing.assert_allclose(slow.bone_orientations, regular.bone_orientations)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t[:-5], r"line 12: bone 'lfemur' has 3 dofs .* 1 values here \(the file may be truncated\)"),
    (lambda t: t + "4\n", r"line 13: frame 4 has no values .* truncated"),
    (lambda t: t.replace("lfemur 90", "lknee 90"), r"line 12: unknown bone 'lknee'"),
    (lambda t: t.replace("lfemur 0 0 0\n2", "lfemur 0 0\n2"), r"line 6: bone 'lfemur' has 3 dofs .* 2 values"),
    (lambda t: t.replace("root 1 18 2", "root 1 x8 2"), r"line 8: 'x8' is not a number"),
    (lambda t: t.replace("\n3\n", "\n5\n"), r"line 10: frame 5 follows frame 2"),
    (lambda t: t.split("1\n", 1)[0], r"no frames"),
])
def test_broken_amc_files_name_the_file_and_line(cmu, edit, message):
    path = cmu / "broken.amc"
    path.write_text(edit(CMU_AMC))
    with pytest.raises(MotionFileError, match=message) as err:
        read_amc(path, read_asf(cmu / "35.asf"))
    assert err.value.path == str(path)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.split(":hierarchy")[0], r"no :hierarchy section"),
    (lambda t: t.replace(":bonedata", ":bones"), r"no :bonedata section"),
    (lambda t: t.replace("lhipjoint lfemur", "lhipjoint lknee"), r"line \d+: hierarchy names bone 'lknee'"),
    (lambda t: t.replace("length 10", "length ten"), r"line \d+: 'ten' is not a number"),
    (lambda t: t.replace("dof rx ry rz", "dof rx ry rz tx"), r"dof tx is not supported"),
    (lambda t: t.replace("    lhipjoint lfemur\n", ""), r"lfemur are not connected"),
])
def test_broken_asf_files_name_the_file_and_problem(cmu, edit, message):
    path = cmu / "broken.asf"
    path.write_text(edit(CMU_ASF))
    with pytest.raises(MotionFileError, match=message) as err:
        read_asf(path)
    assert err.value.path == str(path)


def test_missing_files_are_motion_file_errors(tmp_path):
    with pytest.raises(MotionFileError, match="does not exist"):
        read_asf(tmp_path / "nope.asf")
    (tmp_path / "nope.asf").write_text(CMU_ASF)
    with pytest.raises(MotionFileError, match="does not exist"):
        load_amc(tmp_path / "nope.amc", skeleton_path=tmp_path / "nope.asf")


# --- real HDM05 data -----------------------------------------------------------------------

ACTORS = ("bd", "bk", "dg", "mm", "tr")


@pytest.mark.data
@pytest.mark.parametrize("actor", ACTORS)
def test_hdm05_skeletons_load(shared_data, actor):
    skeleton = read_asf(shared_data / "hdm05" / "asf" / f"HDM_{actor}.asf")
    assert skeleton.n_bones == 31 and skeleton.names[0] == "root"
    assert skeleton.provenance.subject == actor
    assert skeleton.provenance.details["metres_per_unit"] == pytest.approx(UNIT)
    # Rest pose height (head top over toes, Z up) of an adult.
    zeros = np.zeros((1, 3))
    positions, orientations = forward_kinematics(skeleton, zeros, np.array([[1.0, 0, 0, 0]]),
                                                 [None] * skeleton.n_bones)
    height = positions[0, skeleton.index("head"), 2] - positions[0, :, 2].min()
    assert 1.5 < height < 2.0
    np.testing.assert_allclose(np.abs(orientations[0]), np.abs(skeleton.axes), atol=1e-12)


@pytest.mark.data
def test_all_hdm05_cut_motions_load(shared_data):
    files = sorted((shared_data / "hdm05" / "cut_amc").glob("*/*.amc"))
    assert len(files) == 287
    start = time.perf_counter()
    motions = [load_amc(f) for f in files]
    elapsed = time.perf_counter() - start
    print(f"loaded {len(files)} AMC files, {sum(m.n_frames for m in motions)} frames in {elapsed:.2f} s")
    for path, motion in zip(files, motions):
        pos = motion.joint_positions
        assert motion.n_frames > 0 and motion.rate == 120.0, path.name
        assert np.isfinite(pos).all() and np.isfinite(motion.bone_orientations).all(), path.name
        assert motion.skeleton.provenance.subject == path.name.split("_")[1]
        span = np.linalg.norm(motion.joint("head") - motion.joint("ltoes"), axis=1).max()
        assert 1.4 < span < 2.1, path.name
        # Z up, feet on the floor: the lowest joint is near z = 0 most of the time.
        assert -0.3 < pos[..., 2].min() and pos[..., 2].max() < 2.6, path.name
        assert -0.1 < np.median(pos[..., 2].min(axis=1)) < 0.25, path.name


# --- the same HDM05 performance as C3D markers and as AMC skeleton motion --------------------

#: Skeleton joint (distal end of the bone) -> markers whose mean lies near it.
JOINT_MARKERS = {
    "root": ("LFWT", "RFWT", "LBWT", "RBWT"), "lowerneck": ("C7", "CLAV"),
    "head": ("LFHD", "RFHD", "LBHD", "RBHD"),
    "lhumerus": ("LELB",), "rhumerus": ("RELB",), "lwrist": ("LWRA", "LWRB"), "rwrist": ("RWRA", "RWRB"),
    "lfemur": ("LKNE",), "rfemur": ("RKNE",), "ltibia": ("LANK",), "rtibia": ("RANK",),
}


@pytest.fixture(scope="module")
def hdm05_pair(shared_data):
    """(SkeletonMotion, {marker label: (T, 3) metres}) of HDM_dg_06-03_03_120."""
    ezc3d = pytest.importorskip("ezc3d")
    hdm = shared_data / "hdm05"
    motion = load_amc(hdm / "amc" / "HDM_dg_06-03_03_120.amc")
    c3d = ezc3d.c3d(str(hdm / "c3d" / "HDM_dg_06-03_03_120.c3d"))
    assert c3d["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    points = c3d["data"]["points"][:3].transpose(2, 1, 0) / 1000.0  # (T, M, 3) metres
    labels = [label.split(":")[-1] for label in c3d["parameters"]["POINT"]["LABELS"]["value"]]
    return motion, {label: points[:, i] for i, label in enumerate(labels)}


def centre(markers, names):
    return np.mean([markers[n] for n in names], axis=0)


@pytest.mark.data
def test_hdm05_scale_matches_the_markers(hdm05_pair):
    motion, markers = hdm05_pair
    assert motion.n_frames == markers["LKNE"].shape[0] == 202
    dist = lambda a, b: np.linalg.norm(a - b, axis=1).mean()  # noqa: E731
    for side in "LR":
        s = side.lower()
        shank = dist(motion.joint(f"{s}femur"), motion.joint(f"{s}tibia"))
        assert shank == pytest.approx(dist(markers[f"{side}KNE"], markers[f"{side}ANK"]), abs=0.02)
        forearm = dist(motion.joint(f"{s}humerus"), motion.joint(f"{s}wrist"))  # radius + wrist bones
        wrist = centre(markers, (f"{side}WRA", f"{side}WRB"))
        assert forearm == pytest.approx(dist(markers[f"{side}ELB"], wrist), abs=0.03)
    # Top of the head joint vs the head markers (a band around the head).
    head = motion.joint("head")[:, 2].mean()
    assert head == pytest.approx(centre(markers, JOINT_MARKERS["head"])[:, 2].mean(), abs=0.05)


@pytest.mark.data
def test_hdm05_axis_mapping_needs_no_further_rotation(hdm05_pair):
    motion, markers = hdm05_pair
    joints = np.concatenate([motion.joint(j) for j in JOINT_MARKERS])
    targets = np.concatenate([centre(markers, m) for m in JOINT_MARKERS.values()])
    # Without any fit, every joint is within the skin-marker offset of its markers.
    raw = np.linalg.norm(joints - targets, axis=1).reshape(len(JOINT_MARKERS), -1).mean(axis=1)
    assert raw.max() < 0.10, dict(zip(JOINT_MARKERS, raw.round(3)))
    # Best rigid transform (Kabsch) from joints to markers over all frames.
    jc, tc = joints.mean(axis=0), targets.mean(axis=0)
    rotation, _ = Rotation.align_vectors(targets - tc, joints - jc)
    translation = tc - rotation.apply(jc)
    residual = np.linalg.norm(rotation.apply(joints) + translation - targets, axis=1)
    scale = np.sum(rotation.apply(joints - jc) * (targets - tc)) / np.sum((joints - jc) ** 2)
    print(f"Kabsch: rotation {np.degrees(rotation.magnitude()):.2f} deg, translation "
          f"{np.round(translation * 100, 1)} cm, RMS residual {np.sqrt(np.mean(residual ** 2)) * 100:.1f} cm, "
          f"best scale {scale:.4f}")
    assert np.degrees(rotation.magnitude()) < 2.0
    assert np.linalg.norm(translation) < 0.05
    assert np.sqrt(np.mean(residual ** 2)) < 0.07
    assert scale == pytest.approx(1.0, abs=0.03)
    root_residual = residual[:motion.n_frames]  # pelvis centre: no skin offset to speak of
    assert np.sqrt(np.mean(root_residual ** 2)) < 0.03
