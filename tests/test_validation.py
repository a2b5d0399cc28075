"""Virtual sensors against real data: the figures in docs/validation.md must hold."""

import pytest

from app.experiments.validation.real_data import markers_vs_bones, real_vs_virtual

pytestmark = pytest.mark.data


def test_marker_and_bone_sensors_of_one_performance_agree(shared_data):
    hdm = shared_data / "hdm05"
    rows = {r.name: r for r in markers_vs_bones(hdm / "c3d" / "HDM_dg_06-03_03_120.c3d",
                                                hdm / "amc" / "HDM_dg_06-03_03_120.amc")}
    assert set(rows) == {"hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", "right_lower_leg"}
    # The AMC root is fitted to the waist markers; the forearms follow the wrist twist bone.
    assert rows["hip"].rms_pitch_deg < 0.5 and rows["hip"].rms_roll_deg < 0.5
    for arm in ("left_lower_arm", "right_lower_arm"):
        assert rows[arm].rms_pitch_deg < 1.5 and rows[arm].rms_roll_deg < 1.5
        assert rows[arm].mounting_deg < 10, "bone placements should match the marker axes by construction"
    # The ASF tibia has no axial rotation; the shank markers do, which shows in roll.
    for leg in ("left_lower_leg", "right_lower_leg"):
        assert rows[leg].rms_pitch_deg < 4 and rows[leg].rms_roll_deg < 10


def test_real_xsens_units_agree_with_vicon_virtual_sensors_on_held_out_walking(shared_data):
    walk = shared_data / "xsens" / "neura_sparse_walk"
    result = real_vs_virtual(walk, walk / "S02-Trial-Walk-1-vicon.c3d")
    assert "two folds on frames 1119-2073" in result.protocol
    # The data's README reports ~30 ms lag between IMU and Vicon; each half finds about 20 ms.
    assert all(-0.04 < f.offset_s < 0.0 and f.offset_score > 0.8 for f in result.folds)
    rows = {r.name: r for r in result.sensors}
    assert set(rows) == {"hip", "left_upper_leg", "right_upper_leg", "left_lower_leg", "right_lower_leg",
                         "left_ankle", "right_ankle", "left_foot", "right_foot"}
    # docs/validation.md: held-out pitch 1.5-3.6°, roll 1.5-5.5°.
    for row in rows.values():
        assert row.rms_pitch_deg < 4.0 and row.rms_roll_deg < 6.0, row
        assert row.n_scored == 955, row
        # Along the limb (x) and out of it (z) the accelerations follow each other.
        assert row.acc_correlation[0] > 0.4 and row.acc_correlation[2] > 0.6, row
    # The bar for the shanks (LowLeg2) is met: 2.26 / 1.51° and 2.41 / 1.80°.  With the shank
    # segment's own y axis (the previous vicon_segments.toml) roll was 3.7 / 3.9°.
    for name in ("left_lower_leg", "right_lower_leg"):
        assert rows[name].rms_pitch_deg <= 3.0 and rows[name].rms_roll_deg <= 2.5, rows[name]
        assert rows[name].spread_deg < 5.0, rows[name]  # the non-rigid residual was 9-10° before
    # ...the pelvis' is not (2.07 / 3.14°, section 9: the unit does not turn with the Vicon pelvis).
    assert rows["hip"].rms_pitch_deg < 2.5 and rows["hip"].rms_roll_deg < 3.6, rows["hip"]
    # A constant offset of θ/φ cannot stand in for the mounting of a limb unit.
    assert rows["left_lower_leg"].baseline_pitch_deg > 10 * rows["left_lower_leg"].rms_pitch_deg


def test_rates_of_turn_are_not_a_convention_lag_or_unit_error(shared_data):
    from app.experiments.validation.real_data import neura_pair, walking_window
    from app.experiments.validation.rates import rates_of_turn
    walk = shared_data / "xsens" / "neura_sparse_walk"
    rows = rates_of_turn(*neura_pair(walk, walk / "S02-Trial-Walk-1-vicon.c3d"), walking_window(walk))
    for row in rows:
        assert 0.85 < row["ratio"] < 1.2 and abs(row["best_lag"]) <= 1, row  # units and timing are right
        assert row["real_self"] < 0.15, row  # each gyro agrees with its own unit's orientation
        assert row["local"] < 0.7 and row["local"] < row["global"] and row["local"] < row["conjugate"], row
        assert row["lowpass_2hz"] < row["local"], row  # part of the disagreement is above 2 Hz
    # With the shank units' y along the foot's axis their rates agree to 25-35 % (53-61 % before).
    shanks = [r for r in rows if r["name"] in ("left_lower_leg", "right_lower_leg", "left_ankle", "right_ankle")]
    assert len(shanks) == 4 and all(r["local"] < 0.4 for r in shanks), shanks
