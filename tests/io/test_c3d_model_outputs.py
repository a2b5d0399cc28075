"""Model outputs stored as C3D points (Plug-in Gait angles, forces, ...) are not markers: the reader leaves them
out of the marker motion and names them, on the Neura Vicon take and on synthetic files."""

from __future__ import annotations

import ezc3d
import numpy as np
import pytest

from app.commands.info import describe
from app.core.motion import MarkerMotion, Provenance
from app.io.c3d.file import read_c3d, read_c3d_header, write_c3d
from app.io.c3d.labels import split_points
from app.io.errors import MotionFileError

NEURA = "xsens/neura_sparse_walk/S02-Trial-Walk-1-vicon.c3d"
NEURA_ANGLES = ("PelvisAngles", "LHipAngles", "RHipAngles", "LKneeAngles", "RKneeAngles", "LAnkleAngles",
                "RAnkleAngles", "LThighAngles", "RThighAngles", "LShankAngles", "RShankAngles")


def _with_groups(path, groups: dict[str, list[str]]):
    """Add POINT:<group> label lists to a C3D written by :func:`write_c3d` (as Vicon Nexus writes them)."""
    c3d = ezc3d.c3d(str(path))
    for group, labels in groups.items():
        c3d.add_parameter("POINT", group, labels)
    c3d.write(str(path))
    return path


def _take(labels, tmp_path, name="take.c3d"):
    """Markers 1 m above the floor and, for labels ending in Angles/Force, small numbers near zero (degrees,
    newtons: what a model output holds), in millimetres as Vicon writes them."""
    rng = np.random.default_rng(3)
    pos = rng.normal(0.0, 0.05, (30, len(labels), 3)) + np.array([0.4, 0.2, 1.0])
    for i, label in enumerate(labels):
        if label.endswith(("Angles", "Force")):
            pos[:, i] = rng.normal(0.0, 0.02, (30, 3))  # tens of "mm": degrees read as millimetres
    return write_c3d(MarkerMotion(pos, tuple(labels), 100.0, Provenance("t", "test")), tmp_path / name)


@pytest.mark.data
def test_the_vicon_take_reads_its_angles_as_model_outputs_not_markers(shared_data):
    motion = read_c3d(shared_data / NEURA)
    assert motion.n_markers == 30 and not set(NEURA_ANGLES) & set(motion.labels)
    outputs = motion.provenance.details["model_outputs"]
    assert tuple(outputs) == NEURA_ANGLES and set(outputs.values()) == {"angle"}
    # every marker left is on the body, 1.2 to 1.6 m from the lab origin; none sits near the origin any more
    distance = np.nanmedian(np.linalg.norm(motion.positions, axis=2), axis=0)
    assert distance.min() > 1.0, dict(zip(motion.labels, distance.round(2)))
    header = read_c3d_header(shared_data / NEURA)
    assert header["labels"] == motion.labels and header["model_outputs"] == outputs
    lines = describe(motion)
    assert "  model outputs left out (11; angles): " + " ".join(NEURA_ANGLES) in lines
    assert "  markers (30): MIDPEL" in "\n".join(lines)


def test_listed_model_outputs_are_left_out_by_name_with_or_without_subject_prefix(tmp_path):
    labels = ["Sub:LASI", "Sub:LKneeAngles", "Sub:RASI", "Sub:LGroundReactionForce", "Sub:RKneeAngles"]
    path = _with_groups(_take(labels, tmp_path), {"ANGLES": ["Sub:LKneeAngles", "RKneeAngles"],
                                                  "FORCES": ["LGroundReactionForce"]})
    motion = read_c3d(path)
    assert motion.labels == ("LASI", "RASI")
    assert dict(motion.provenance.details["model_outputs"]) == {
        "LKneeAngles": "angle", "LGroundReactionForce": "force", "RKneeAngles": "angle"}
    assert np.nanmin(np.linalg.norm(motion.positions, axis=2)) > 0.5  # only the markers remain
    assert read_c3d_header(path)["labels"] == motion.labels
    assert "  model outputs left out (3; angles, forces): LKneeAngles LGroundReactionForce RKneeAngles" \
        in describe(motion)


def test_a_label_that_only_looks_like_an_output_stays_a_marker(tmp_path):
    motion = read_c3d(_take(["LASI", "LKneeAngles"], tmp_path))  # no POINT:ANGLES: the file does not say so
    assert motion.labels == ("LASI", "LKneeAngles") and not motion.provenance.details["model_outputs"]
    assert not any(line.startswith("  model outputs") for line in describe(motion))


def test_a_file_of_model_outputs_only_says_it_holds_no_markers(tmp_path):
    path = _with_groups(_take(["LKneeAngles", "RKneeAngles"], tmp_path, "angles.c3d"),
                        {"ANGLES": ["LKneeAngles", "RKneeAngles"]})
    with pytest.raises(MotionFileError) as info:
        read_c3d(path)
    assert "angles.c3d" in str(info.value) and "no 3D marker points (only 2 model outputs (angles))" in str(info.value)


def test_split_points_keeps_file_order_and_ignores_empty_entries():
    parameters = {"POINT": {"ANGLES": ["", "B:LHipAngles"], "POWERS": ["LHipPower"], "MODELED_MARKERS": ["LHJC"]}}
    markers, outputs = split_points(parameters, ["A:LHJC", "", "A:LHipAngles", "LASI", "A:LHipPower"])
    assert markers == [0, 1, 3] and outputs == {2: "angle", 4: "power"}  # modelled markers are positions
