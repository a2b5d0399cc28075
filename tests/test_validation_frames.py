"""The roll-axis choice, the same-shank floor and the gyro re-fusion of app.experiments.validation.frames."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.inertial import SensorTrack
from app.io.placements import read_placements
from app.paths import resource
from app.experiments.validation.frames import LEGS, gyro_refused, with_leg_y


def _turning_track(rate=100.0, n=800, seed=0):
    """A unit turning smoothly, its quaternion the exact integral of its gyro."""
    t = np.arange(n) / rate
    gyr = np.stack([1.5 * np.sin(2 * np.pi * 0.9 * t), 0.8 * np.cos(2 * np.pi * 1.7 * t + 0.3),
                    0.4 * np.sin(2 * np.pi * 0.4 * t + 1.0)], axis=1)
    steps = Rotation.from_rotvec(0.5 * (gyr[1:] + gyr[:-1]) / rate)
    q = [Rotation.from_rotvec([0.2, -0.1, 0.5])]
    for step in steps:
        q.append(q[-1] * step)
    quat = Rotation.concatenate(q).as_quat(scalar_first=True)
    return SensorTrack("hip", np.zeros((n, 3)), gyr, np.full((n, 3), np.nan), quat)


def _angle_deg(a, b):
    return np.degrees((Rotation.from_quat(a, scalar_first=True).inv()
                       * Rotation.from_quat(b, scalar_first=True)).magnitude())


def test_a_unit_consistent_with_its_gyro_is_left_as_it_is():
    track = _turning_track()
    refused = gyro_refused(track, 100.0, 0.2)
    assert _angle_deg(track.quat, refused.quat).max() < 0.05


def test_orientation_wobble_the_gyro_does_not_see_is_removed():
    track = _turning_track()
    t = np.arange(track.n_frames) / 100.0
    # A 3 Hz tilt the gyro never measured (what a filter mixing acceleration into ĝ would add).
    wobble = Rotation.from_rotvec(np.radians(3.0) * np.sin(2 * np.pi * 3.0 * t)[:, None] * [1.0, 0.0, 0.0])
    noisy = (wobble * Rotation.from_quat(track.quat, scalar_first=True)).as_quat(scalar_first=True)
    refused = gyro_refused(SensorTrack("hip", track.acc, track.gyr, track.mag, noisy), 100.0, 0.5)
    inner = slice(100, -100)  # away from the filter's ends
    assert _angle_deg(track.quat, noisy)[inner].max() > 2.5
    assert _angle_deg(track.quat, refused.quat)[inner].max() < 0.3


def test_leg_y_candidates_change_only_the_leg_units_secondary_axis():
    shipped = read_placements(resource("placements", "vicon_segments.toml"))
    thighs = with_leg_y(shipped, "thigh")
    for before, after in zip(shipped.sensors, thighs.sensors):
        assert before.primary == after.primary and before.origin == after.origin
        if before.name in LEGS:
            side = "L" if before.name.startswith("left") else "R"
            assert after.secondary.start == (f"{side}FEO",) and after.secondary.end == (f"q{side}THY",)
        else:
            assert after.secondary == before.secondary
    # The shipped file already uses the foot's y for the shank units, the thigh's own for the thighs.
    foot = {p.name: p.secondary for p in with_leg_y(shipped, "foot").sensors}
    own = {p.name: p.secondary for p in shipped.sensors}
    assert all(own[n] == foot[n] for n in LEGS if "upper" not in n)
    assert all(own[n] == thighs.sensors[[p.name for p in thighs.sensors].index(n)].secondary
               for n in LEGS if "upper" in n)


@pytest.mark.data
def test_fit_halves_choose_the_foot_axis_for_the_shank_units(shared_data):
    from app.io.loader import load_motion
    from app.experiments.validation.real_data import VICON, neura_pair, walking_window
    from app.experiments.validation.frames import refused_errors, roll_axis_candidates, same_shank_floor
    walk = shared_data / "xsens" / "neura_sparse_walk"
    window = walking_window(walk)
    real, virtual = neura_pair(walk, walk / VICON)
    rows = roll_axis_candidates(real, load_motion(walk / VICON),
                                read_placements(resource("placements", "vicon_segments.toml")), window)
    chosen = {r["sensor"]: r for r in rows if r["chosen"]}
    assert set(chosen) == set(LEGS)
    for name in ("left_lower_leg", "right_lower_leg", "left_ankle", "right_ankle"):
        assert chosen[name]["segment"] == "foot", chosen[name]
        own = next(r for r in rows if r["sensor"] == name and r["segment"] == "shank")
        # docs/validation.md section 7: 1.1-1.7° on the fit halves against 3.3-4.0° with the shank's own y.
        assert max(chosen[name]["fit_roll"]) < 2.0 and min(own["fit_roll"]) > 3.0, (chosen[name], own)
    # The thighs' halves disagree, so they keep their own segment's axis.
    assert chosen["left_upper_leg"]["segment"] == chosen["right_upper_leg"]["segment"] == "thigh"
    floor = {r["pair"]: r for r in same_shank_floor(real, window)}
    assert all(r["pitch"] < 2.0 and r["roll"] < 3.5 for r in floor.values()), floor
    refused = refused_errors(real, virtual, window, cutoffs=(0.2, 1.0))
    # The pelvis unit's orientation is what its own gyro says: re-fusing it moves roll by < 0.3°.
    assert all(abs(r["roll"] - refused[0]["roll"]) < 0.3 for r in refused), refused
