"""The paper's feature sets on sensors whose pitch and roll are known."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.features.pipeline import feature_matrix
from app.core.features.pitch_roll import pitch_roll
from app.core.features.sets import feature_names
from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.core.placements import PAPER_SENSORS
from app.core.virtual_sensors import GRAVITY


def _track(name, rot: Rotation, global_acc):
    n = len(rot)
    acc = rot.inv().apply(global_acc + GRAVITY)
    return SensorTrack(name, acc=acc, gyr=np.zeros((n, 3)), mag=np.full((n, 3), np.nan),
                       quat=rot.as_quat(scalar_first=True))


def _recording(rots, global_acc):
    tracks = tuple(_track(name, rot, global_acc) for name, rot in zip(PAPER_SENSORS, rots))
    return InertialRecording(tracks, 100.0, Provenance("synthetic", "test"))


def test_static_sensor_x_up_has_zero_pitch_and_right_angle_roll():
    # Sensor x axis pointing up: the rotation taking local x to global z.
    up = Rotation.from_euler("y", -90, degrees=True)
    rec = _recording([Rotation.concatenate([up] * 4)] * 5, np.zeros((4, 3)))
    ghat = feature_matrix(rec, "ghat")
    ahat = feature_matrix(rec, "ahat")
    assert ghat.shape == (4, 10) and ahat.shape == (4, 10)
    np.testing.assert_allclose(ghat[:, 0::2], 0.0, atol=1e-7)
    np.testing.assert_allclose(ghat[:, 1::2], np.pi / 2, atol=1e-7)
    np.testing.assert_allclose(ahat, ghat, atol=1e-7)  # at rest θ̃ = θ
    np.testing.assert_allclose(np.linalg.norm(feature_matrix(rec, "a")[:, :3], axis=1), 9.81)


def test_pitch_follows_a_known_tilt_and_acceleration_corrupts_the_approximation():
    tilt = np.radians(np.linspace(0, 170, 50))
    # Rotate about global y so the sensor x axis (initially horizontal) tilts towards up.
    rot = Rotation.from_euler("y", -tilt[:, None])
    quiet = feature_matrix(_recording([rot] * 5, np.zeros((50, 3))), "ghat")
    np.testing.assert_allclose(quiet[:, 0], np.arccos(np.sin(tilt)), atol=1e-7)  # angle of x to up
    shaken = _recording([rot] * 5, np.tile([15.0, 0.0, 0.0], (50, 1)))
    # θ from orientation ignores the motion; θ̃ from acceleration does not.
    np.testing.assert_allclose(feature_matrix(shaken, "ghat"), quiet, atol=1e-7)
    assert np.abs(feature_matrix(shaken, "ahat")[:, 0] - quiet[:, 0]).max() > 0.5


def test_feature_names_match_columns_and_sets():
    assert len(feature_names("a")) == 15 and feature_names("a")[0] == "a_hip_x"
    assert feature_names("ahat")[:2] == ["theta_tilde_hip", "phi_tilde_hip"]
    assert feature_names("ghat")[-1] == "phi_right_lower_leg"
    with pytest.raises(ValueError, match="unknown feature set"):
        feature_names("b")


def test_missing_sensor_or_orientation_is_a_clear_error():
    rot = Rotation.identity(3)
    rec = _recording([rot] * 5, np.zeros((3, 3))).select(PAPER_SENSORS[:4])
    with pytest.raises(KeyError, match="right_lower_leg"):
        feature_matrix(rec, "a")
    full = _recording([rot] * 5, np.zeros((3, 3)))
    no_quat = InertialRecording(tuple(SensorTrack(s.name, s.acc, s.gyr, s.mag, np.full((3, 4), np.nan))
                                      for s in full.sensors), 100.0, full.provenance)
    with pytest.raises(ValueError, match="needs orientations"):
        feature_matrix(no_quat, "ghat")


def test_pitch_roll_clips_rounding():
    pitch, roll = np.moveaxis(pitch_roll(np.array([[1.0 + 1e-12, 0.0, 0.0]])), -1, 0)
    assert pitch[0] == 0.0 and roll[0] == pytest.approx(np.pi / 2)


def test_pitch_roll_is_shape_agnostic_over_leading_axes():
    rng = np.random.default_rng(3)
    direction = rng.normal(size=(4, 5, 3))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    angles = pitch_roll(direction)
    assert angles.shape == (4, 5, 2)
    np.testing.assert_allclose(angles, pitch_roll(direction.reshape(-1, 3)).reshape(4, 5, 2), rtol=0, atol=0)
    np.testing.assert_allclose(pitch_roll(direction[2, 3]), np.arccos(direction[2, 3, :2]), atol=1e-15)
    assert pitch_roll(np.zeros((0, 3))).shape == (0, 2)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        pitch_roll(np.zeros((4, 2)))
