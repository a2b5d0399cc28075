"""The demo take as ground truth: files written, read back, and the paper's claims checked on them."""

import csv

import numpy as np
import pytest

from app.core import rotations
from app.core.alignment import estimate_mounting, estimate_time_offset, shift_onto
from app.core.features.pipeline import feature_matrix
from app.io.demo_files import ensure_demo_data
from app.io.loader import load_motion, sensors_of


@pytest.fixture(scope="module")
def demo():
    paths = ensure_demo_data()
    virtual = sensors_of(load_motion(paths.c3d))
    simulated = load_motion(paths.xsens)
    truth = np.load(paths.truth)
    with open(paths.segments, encoding="utf-8") as handle:
        segments = list(csv.DictReader(handle))
    return paths, virtual, simulated, truth, segments


def test_demo_is_cached_and_complete(demo):
    paths = demo[0]
    assert paths.complete() and ensure_demo_data() == paths
    assert [s["label"] for s in demo[4]][0] == "rotate_arms"


def test_virtual_sensors_from_the_c3d_match_the_true_orientations(demo):
    _, virtual, _, truth, _ = demo
    for name in virtual.names:
        err = np.degrees(rotations.angle_between(virtual.sensor(name).quat, truth[f"{name}/quat"]))
        assert np.nanmax(err) < 0.01, name  # only float32 rounding in the C3D file separates them
        acc_err = np.linalg.norm(virtual.sensor(name).global_acc - truth[f"{name}/global_acc"], axis=1)
        assert np.sqrt(np.nanmean(acc_err ** 2)) < 2.0, name  # m/s²; smoothing rounds off the fastest peaks


def _phase(recording, segment, key):
    t = recording.times
    return (t >= float(segment[key[0]])) & (t < float(segment[key[1]]))


@pytest.mark.parametrize("which", ["virtual", "simulated"])
def test_at_rest_gravity_alone_and_pitch_estimates_agree(demo, which):
    _, virtual, simulated, _, segments = demo
    rec = virtual if which == "virtual" else simulated
    first = segments[0]
    still = rec.times < float(first["active_start_s"]) - 0.3
    for track in rec.sensors:
        assert np.nanmean(np.linalg.norm(track.acc[still], axis=1)) == pytest.approx(9.81, abs=0.05)
    diff = feature_matrix(rec, "ahat")[still] - feature_matrix(rec, "ghat")[still]
    assert np.degrees(np.nanmax(np.abs(diff))) < (0.05 if which == "virtual" else 2.0)


@pytest.mark.parametrize("which", ["virtual", "simulated"])
def test_theta_tilde_departs_from_theta_as_the_arm_circles_speed_up(demo, which):
    """The paper's Fig. 3: θ̃₂ of the left forearm loses the pitch when the motion gets fast."""
    _, virtual, simulated, _, segments = demo
    rec = virtual if which == "virtual" else simulated
    arms = next(s for s in segments if s["label"] == "rotate_arms")
    active = np.flatnonzero(_phase(rec, arms, ("active_start_s", "active_stop_s")))
    ahat, ghat = feature_matrix(rec, "ahat"), feature_matrix(rec, "ghat")
    col = 2  # θ of s2, the left lower arm
    rms = [np.degrees(np.sqrt(np.nanmean((ahat[i, col] - ghat[i, col]) ** 2))) for i in np.array_split(active, 3)]
    assert rms[0] < rms[1] < rms[2]
    assert rms[2] > 3 * rms[0] and rms[2] > 45


def test_simulated_mtx_aligns_with_its_virtual_twin(demo):
    _, virtual, simulated, _, _ = demo
    found = estimate_time_offset(simulated, virtual, signal_kind="gyr", max_lag_s=1.0)
    assert abs(found.offset) < 0.005 and found.score > 0.9
    on_virtual = shift_onto(simulated, virtual, found.offset)
    for name in virtual.names:
        quat, rms = estimate_mounting(on_virtual.sensor(name), virtual.sensor(name))
        # No mounting error was simulated; what is found stays within the MTx orientation accuracy (~2°).
        assert np.degrees(2 * np.arccos(min(1.0, abs(quat[0])))) < 2.5, name
        assert rms < 3.0, name
