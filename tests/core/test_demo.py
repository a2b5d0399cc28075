"""The synthetic demo performer: its ground truth must be right, its noise as stated."""

from __future__ import annotations

import itertools
import tomllib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.demo import MOTION_CLASSES, NOISE_FREE, generate_clip, generate_demo
from app.core.demo.body import _intrinsic_xyz
from app.core.demo.noise import COUNTER_MODULUS, MtxNoiseModel, simulate_unit
from app.core.demo.sensors import EARTH_FIELD, GRAVITY, SENSOR_ORDER
from app.core.inertial import SensorTrack
from app.core.rotations import conjugate, from_matrices, angle_between, multiply, rotate, rotate_inverse, to_rotation
from app.core.demo.markers import hdm05_labels
from app.core.virtual_sensors import virtual_sensors
from app.io.placements import builtin_placements
from app.paths import resource


@pytest.fixture(scope="module")
def take():
    return generate_demo(seed=0)


def _standing_masks(take, times, margin=0.1):
    """Times at least ``margin`` s away from any active part (quiet standing)."""
    mask = np.ones(times.shape, bool)
    for seg in take.segments:
        mask &= ~((times > seg.active_start_s - margin) & (times < seg.active_stop_s + margin))
    return mask


def test_marker_layout_is_the_hdm05_set_in_metres(take):
    with open(resource("markersets", "hdm05_41.toml"), "rb") as fh:
        labels = tuple(tomllib.load(fh)["markerset"]["labels"])
    assert take.markers.labels == labels
    assert take.markers.positions.shape == (take.markers.n_frames, 41, 3)
    assert take.markers.rate == 120.0 and take.markers.units == "m"
    heads = take.markers.marker("LFHD")[:, 2]
    assert 1.4 < heads[0] < 1.9  # an adult's forehead height in metres
    assert not np.isnan(take.markers.positions).any()


def test_markers_are_rigid_on_their_segments(take):
    pos = take.markers.positions
    segments = take.layout.segments
    for seg in np.unique(segments):
        cols = np.flatnonzero(segments == seg)
        for i, j in itertools.combinations(cols, 2):
            dist = np.linalg.norm(pos[:, i] - pos[:, j], axis=1)
            assert np.ptp(dist) < 1e-9, (take.layout.labels[i], take.layout.labels[j])
    # markers on different segments do move against each other (the check can fail)
    across = np.linalg.norm(take.markers.marker("LWRA") - take.markers.marker("LSHO"), axis=1)
    assert np.ptp(across) > 0.2


def test_virtual_sensors_on_noise_free_markers_reproduce_the_true_sensor_frames(take):
    """The markers are laid out so the built-in placement rule gives the mounted sensor frames exactly."""
    virtual = virtual_sensors(take.markers, builtin_placements("markers"))
    truth = take.truth_mocap_rate
    assert truth.names == SENSOR_ORDER == virtual.names
    for track in truth.sensors:
        v = virtual.sensor(track.name)
        assert np.nanmax(np.degrees(angle_between(v.quat, track.quat))) < 0.01
        assert np.abs(v.position - track.position).max() < 1e-9


def test_marker_labels_match_the_markerset_resource():
    names = tomllib.loads(resource("markersets", "hdm05_41.toml").read_text())["markerset"]["labels"]
    assert tuple(names) == hdm05_labels()


def test_truth_during_quiet_standing_is_gravity_only(take):
    for truth in (take.truth_mocap_rate, take.truth_inertial_rate):
        still = _standing_masks(take, truth.times)
        assert still.sum() > 5 * truth.rate  # every clip has standing phases
        for track in truth.sensors:
            assert np.abs(track.global_acc[still]).max() < 1e-6
            assert np.abs(track.gyr[still]).max() < 1e-6
            expected = rotate_inverse(track.quat[still], GRAVITY)
            assert np.abs(track.acc[still] - expected).max() < 1e-6


def test_measured_acceleration_at_rest_is_g_plus_noise(take):
    rec = take.inertial
    still = _standing_masks(take, rec.times)
    sigma = take.simulation.noise_model.noise_std(rec.rate)["acc"]
    bias_sigma = take.simulation.noise_model.bias_std()["acc"]
    for track in rec.sensors:
        norm = np.linalg.norm(track.acc[still], axis=1)
        assert abs(norm.mean() - 9.81) < 4 * bias_sigma * np.sqrt(3)
        assert 0.8 * sigma < norm.std() < 1.3 * sigma


def test_every_class_starts_and_ends_with_a_second_of_standing():
    for name in MOTION_CLASSES:
        clip = generate_clip(name, seed=2, noise=NOISE_FREE)
        (segment,) = clip.segments
        assert segment.label == name
        assert segment.active_start_s >= 1.0 and segment.stop_s - segment.active_stop_s >= 1.0
        truth = clip.truth_mocap_rate
        t = truth.times
        quiet = (t <= segment.active_start_s) | (t >= segment.active_stop_s)
        moving = ~quiet
        for track in truth.sensors:
            assert np.abs(track.gyr[quiet]).max() < 1e-6, (name, track.name)
            assert np.abs(track.global_acc[quiet]).max() < 1e-6, (name, track.name)
        assert max(np.abs(tr.gyr[moving]).max() for tr in truth.sensors) > 0.5, name


def test_truth_acceleration_is_the_second_derivative_of_position(take):
    h = 1.0 / take.truth_mocap_rate.rate
    for track in take.truth_mocap_rate.sensors:
        p = track.position
        d2 = (-p[4:] + 16 * p[3:-1] - 30 * p[2:-2] + 16 * p[1:-3] - p[:-4]) / (12 * h * h)
        err = d2 - track.global_acc[2:-2]
        scale = np.sqrt(np.mean(track.global_acc**2)) + 0.1
        assert np.sqrt(np.mean(err**2)) < 0.01 * scale, track.name
        assert np.abs(err).max() < 0.02 * np.abs(track.global_acc).max() + 0.01, track.name


def test_rate_of_turn_matches_the_orientation_change(take):
    truth = take.truth_mocap_rate
    dt = 1.0 / truth.rate
    for track in truth.sensors:
        step = multiply(conjugate(track.quat[:-1]), track.quat[1:])  # body-frame increment
        rate = to_rotation(step)[0].as_rotvec() / dt
        mean = 0.5 * (track.gyr[:-1] + track.gyr[1:])
        err = rate - mean
        assert np.sqrt(np.mean(err**2)) < 0.01 * np.sqrt(np.mean(track.gyr**2)) + 1e-9, track.name


def test_magnetic_field_is_the_earth_field_in_sensor_coordinates(take):
    for track in take.truth_inertial_rate.sensors:
        assert np.allclose(np.linalg.norm(track.mag, axis=1), 1.0)
        assert np.allclose(rotate(track.quat, track.mag), EARTH_FIELD, atol=1e-12)
    inclination = np.degrees(np.arctan2(-EARTH_FIELD[2], EARTH_FIELD[0]))
    assert 50 < inclination < 75


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotate_arms_six_circles_each_faster_last_three_times_first(seed):
    clip = generate_clip("rotate_arms", seed=seed, noise=NOISE_FREE)
    m = clip.markers
    for side in "LR":
        wrist = 0.5 * (m.marker(side + "WRA") + m.marker(side + "WRB"))
        arm = wrist - m.marker(side + "SHO")
        angle = np.unwrap(np.arctan2(arm[:, 0], -arm[:, 2]))
        angle -= angle[0]
        assert abs(angle[-1] - 6 * 2 * np.pi) < 0.2  # six full turns, ending where it began
        start = m.times[np.argmax(angle > 0.01)]
        stop = m.times[np.argmax(angle > angle[-1] - 0.01)]
        crossings = [np.interp(2 * np.pi * k, angle, m.times) for k in range(1, 6)]
        durations = np.diff([start, *crossings, stop])
        assert np.all(np.diff(durations) < 0), durations  # each circle faster than the last
        assert 2.6 < durations[0] / durations[-1] < 3.5, durations


def test_simulated_noise_matches_the_stated_model(take):
    model = take.simulation.noise_model
    std, bias_std, limit = model.noise_std(take.inertial.rate), model.bias_std(), model.full_scale()
    for track in take.inertial.sensors:
        truth = take.truth_inertial_rate.sensor(track.name)
        bias = take.simulation.errors[track.name].bias
        for name in ("acc", "gyr", "mag"):
            clean = getattr(truth, name)
            inside = (np.abs(clean) < 0.95 * limit[name]).all(axis=1)
            residual = getattr(track, name)[inside] - clean[inside]
            assert np.allclose(residual.std(axis=0), std[name], rtol=0.1), (track.name, name)
            assert np.allclose(residual.mean(axis=0), bias[name], atol=0.2 * std[name]), (track.name, name)
            assert np.all(np.abs(bias[name]) < 5 * bias_std[name])


def test_orientation_error_within_the_data_sheet_accuracy(take):
    rec, truth = take.inertial, take.truth_inertial_rate
    # the fusion filter's dynamic error takes a moment to settle after a movement
    still = _standing_masks(take, rec.times, margin=0.7)
    first = take.segments[0]
    circling = (rec.times > first.active_start_s + 1) & (rec.times < first.active_stop_s - 1)
    for track in rec.sensors:
        ref = truth.sensor(track.name)
        error = np.degrees(to_rotation(multiply(track.quat, conjugate(ref.quat)))[0].as_rotvec())
        assert np.abs(error[still, :2]).max() < 0.5  # roll/pitch about global horizontal axes
        assert np.abs(error[still, 2]).max() < 1.0  # heading
        if track.name.endswith("lower_arm"):
            rms = np.sqrt(np.mean(np.sum(error[circling] ** 2, axis=1)))
            assert 1.0 < rms < 3.0


def test_output_saturates_at_full_scale():
    n = 200
    model = MtxNoiseModel()
    big = np.tile([80.0, -70.0, 9.0], (n, 1))
    spin = np.tile([30.0, 0.0, -25.0], (n, 1))  # rad/s, beyond ±1200 °/s
    track = SensorTrack("test", acc=big, gyr=spin, mag=np.tile([0.4, 0.0, -0.9], (n, 1)),
                        quat=np.tile([1.0, 0, 0, 0], (n, 1)), global_acc=np.zeros((n, 3)))
    out, _ = simulate_unit(track, np.arange(n) / 100.0, 100.0, np.random.default_rng(0), model)
    assert np.all(out.acc[:, 0] == 50.0) and np.all(out.acc[:, 1] == -50.0)
    assert np.allclose(out.gyr[:, [0, 2]], np.radians([1200.0, -1200.0]))
    assert abs(out.acc[:, 2].mean() - 9.0) < 0.1  # unsaturated axes keep their value


def test_sample_counter_is_16_bit_and_wraps(take):
    counters = [track.counter for track in take.inertial.sensors]
    assert all(np.array_equal(c, counters[0]) for c in counters)
    c = counters[0]
    assert c.min() >= 0 and c.max() < COUNTER_MODULUS
    assert np.all((np.diff(c) % COUNTER_MODULUS) == 1)
    assert np.any(np.diff(c) == 1 - COUNTER_MODULUS)  # the demo take crosses 65535 -> 0
    clip = generate_clip("squat", seed=1, counter_start=65530)
    assert list(clip.inertial.sensors[0].counter[:8]) == [65530, 65531, 65532, 65533, 65534, 65535, 0, 1]


def test_generation_is_deterministic_for_a_seed(take):
    again = generate_demo(seed=0)
    assert np.array_equal(again.markers.positions, take.markers.positions)
    for a, b in zip(again.inertial.sensors, take.inertial.sensors):
        for name in ("acc", "gyr", "mag", "quat"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
    other = generate_clip("punch", seed=4)
    same = generate_clip("punch", seed=4)
    different = generate_clip("punch", seed=5)
    assert np.array_equal(other.inertial.sensors[1].acc, same.inertial.sensors[1].acc)
    assert other.markers.n_frames != different.markers.n_frames or not np.allclose(
        other.markers.positions, different.markers.positions)


def test_mounting_error_and_time_offset_of_the_simulated_units():
    clean = generate_clip("kick", seed=3, noise=NOISE_FREE)
    tilted = generate_clip("kick", seed=3, noise=NOISE_FREE, mounting_error_deg=3.0)
    for track in tilted.inertial.sensors:
        angle = np.degrees(angle_between(track.quat, clean.truth_inertial_rate.sensor(track.name).quat))
        assert np.allclose(angle, 3.0, atol=1e-6)
        mount = tilted.simulation.mounting[track.name]
        expected = rotate_inverse(mount[None].repeat(track.n_frames, 0),
                                  clean.truth_inertial_rate.sensor(track.name).acc)
        assert np.abs(track.acc - expected).max() < 1e-6
    late = generate_clip("kick", seed=3, noise=NOISE_FREE, time_offset_s=0.02)  # 2 samples at 100 Hz
    for track in late.inertial.sensors:
        ref = clean.truth_inertial_rate.sensor(track.name)
        assert np.abs(track.acc[:-2] - ref.acc[2:]).max() < 1e-6


def test_demo_take_segments(take):
    labels = [s.label for s in take.segments]
    assert labels[0] == "rotate_arms" and set(labels) == set(MOTION_CLASSES)
    assert take.segments[0].start_s == 0.0
    for a, b in zip(take.segments[:-1], take.segments[1:]):
        assert a.stop_s == pytest.approx(b.start_s)
    assert 20.0 < take.markers.duration < 60.0
    assert take.inertial.rate == 100.0 and take.inertial.names == SENSOR_ORDER
    assert take.truth_inertial_rate.n_frames == take.inertial.n_frames


def test_body_scale_changes_the_performer():
    small = generate_clip("walk", seed=1, actor_scale=0.9)
    large = generate_clip("walk", seed=1, actor_scale=1.1)
    ratio = large.markers.marker("LFHD")[0, 2] / small.markers.marker("LFHD")[0, 2]
    assert ratio == pytest.approx(1.1 / 0.9, rel=1e-6)


def test_closed_form_joint_rotation_equals_scipy():
    angles = np.random.default_rng(1).uniform(-3, 3, size=(50, 3))
    expected = Rotation.from_euler("XYZ", angles).as_matrix()
    assert np.abs(_intrinsic_xyz(*angles.T) - expected).max() < 1e-12


def test_unknown_class_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="rotate_arms"):
        generate_clip("cartwheel")
