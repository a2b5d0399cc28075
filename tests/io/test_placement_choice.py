"""Marker-set recognition: the built-in sensor placements a file's labels fit."""

from pathlib import Path

import numpy as np
import pytest

from app.core.motion import MarkerMotion, Provenance
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of
from app.io.placement_choice import builtin_marker_sets, choose_placements, fitting_sets, needs_message
from app.io.placements import read_placements
from app.paths import resource

HDM05_TO_PLUG_IN_GAIT = {"LFWT": "LASI", "RFWT": "RASI", "LBWT": "LPSI", "RBWT": "RPSI",
                         "LSHN": "LTIB", "RSHN": "RTIB"}


def _plug_in_gait(drop=(), sacrum=False):
    """The demo performer's 41 markers renamed to Plug-in Gait (waist -> iliac spines, shin -> tibia)."""
    from app.io.demo_files import ensure_demo_data
    demo = load_motion(ensure_demo_data().c3d)[:240]
    labels = [HDM05_TO_PLUG_IN_GAIT.get(n, n) for n in demo.labels]
    positions = np.array(demo.positions)
    if sacrum:
        i, j = labels.index("LPSI"), labels.index("RPSI")
        positions[:, i] = (positions[:, i] + positions[:, j]) / 2
        labels[i], labels[j] = "SACR", "RPSI_unused"
    keep = [k for k, n in enumerate(labels) if n not in drop]
    return MarkerMotion(positions[:, keep], tuple(labels[k] for k in keep), demo.rate,
                        Provenance("pig.c3d", "c3d"), units=demo.units)


def test_every_built_in_set_reads_and_names_its_source():
    sets = builtin_marker_sets()
    assert [s.name for s in sets][0] == "HDM05 41 markers" and len(sets) == 4
    for placements in sets:
        text = Path(placements.source).read_text(encoding="utf-8")
        assert text.startswith("#") and placements.markers  # a comment saying where the set comes from


def test_plug_in_gait_full_lower_body_and_sacrum():
    full = _plug_in_gait()
    assert [s.name for s in fitting_sets(full.labels)] == ["Vicon Plug-in Gait full body",
                                                           "Vicon Plug-in Gait lower body"]
    virtual = sensors_of(full)
    assert "left_lower_arm" in virtual.names and np.isfinite(virtual.sensor("hip").quat).all()
    lower = _plug_in_gait(drop=("LWRA", "LWRB", "RWRA", "RWRB", "LELB", "RELB"))
    assert choose_placements(lower.labels).name == "Vicon Plug-in Gait lower body"
    with_sacrum = _plug_in_gait(sacrum=True)
    chosen = choose_placements(with_sacrum.labels)
    assert chosen.name == "Vicon Plug-in Gait full body" and "SACR" in chosen.markers
    hip = sensors_of(with_sacrum).sensor("hip")
    assert np.isfinite(hip.quat).all()


def test_a_file_that_fits_nothing_says_what_each_set_needs():
    few = MarkerMotion(np.zeros((5, 2, 3)), ("LFHD", "SACR"), 120.0, Provenance("tiny.c3d", "c3d"))
    assert choose_placements(few.labels) is None
    with pytest.raises(MotionFileError) as err:
        sensors_of(few)
    text = str(err.value)
    assert "tiny.c3d" in text and "LBWT" in text and "MIDPEL" in text and "LASI" in text
    assert "LPSI (or SACR)" not in text  # SACR is there, so the pelvis needs only the iliac spines
    hdm = read_placements(resource("placements", "hdm05_markers.toml"))
    assert "HDM05 41 markers needs" in needs_message(few.labels, [hdm])


@pytest.mark.data
@pytest.mark.parametrize("relative, expected", [
    ("hdm05/c3d/HDM_bd_05-01_01_120.c3d", "HDM05 41 markers"),
    ("hdm05/c3d/HDM_mm_01-02_03_120.c3d", "HDM05 41 markers"),
    ("hdm05/c3d/HDM_dg_06-03_03_120.c3d", "HDM05 41 markers"),
    ("cmu/85_02.c3d", "HDM05 41 markers"),
    ("cmu/85_12.c3d", "HDM05 41 markers"),
    ("cmu/135_02.c3d", "HDM05 41 markers"),
    ("xsens/neura_sparse_walk/S02-Trial-Walk-1-vicon.c3d", "Vicon segments (Plug-in Gait outputs)"),
    ("c3d_misc/Vicon.c3d", None), ("c3d_misc/Qualisys.c3d", None), ("c3d_misc/BTS.c3d", None),
    ("c3d_misc/Optotrak.c3d", None), ("c3d_misc/FP_Type1.c3d", None), ("c3d_misc/03_rolling.c3d", None),
    ("c3d_misc/LShoulderFlexExt.c3d", None),
])
def test_real_files_fit_the_set_they_were_recorded_with(shared_data, relative, expected):
    motion = load_motion(shared_data / relative)
    chosen = choose_placements(motion.labels)
    assert (chosen.name if chosen else None) == expected
    if expected:
        virtual = sensors_of(motion)
        assert virtual.names == chosen.names
        assert np.isfinite(virtual.sensors[0].quat).mean() > 0.9
    else:
        with pytest.raises(MotionFileError, match="fit none of the sensor placements"):
            sensors_of(motion)
