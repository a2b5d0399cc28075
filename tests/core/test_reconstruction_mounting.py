"""The units' mounting estimate, and taking it off the orientations the neighbour search sees."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core import rotations
from app.core.reconstruction import ReconstructionSettings, Reconstructor, SensorFrame, build_knowledge_base
from app.core.reconstruction.mounting import MountingEstimate, unmounted
from app.core.reconstruction.sensor_features import frame_features, window_vectors
from app.io.loader import load_motion
from app.io.placements import builtin_placements

JOG = "jogLeftCircle4StepsRstart/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc"


def _angles(a, b):
    return np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0, 1)))


def _mounts(n, degrees=15.0, seed=3):
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return Rotation.from_rotvec(axes * np.radians(degrees)).as_quat(scalar_first=True)


def test_unmounted_takes_the_whole_or_a_fraction_of_the_mounting_off():
    quat = Rotation.random(5, random_state=1).as_quat(scalar_first=True)
    mount = _mounts(5, 20.0)
    mounted = rotations.multiply(quat, mount)
    assert _angles(unmounted(mounted, mount), quat).max() < 1e-4  # degrees (arccos rounding)
    assert _angles(unmounted(mounted, mount, 0.0), mounted).max() < 1e-4  # degrees (arccos rounding)
    assert np.allclose(_angles(unmounted(mounted, mount, 0.5), quat), 10.0, atol=1e-4)
    frames = np.stack([mounted, mounted])  # (T, S, 4) too
    assert _angles(unmounted(frames, mount), np.stack([quat, quat])).max() < 1e-4  # degrees (arccos rounding)


def test_the_estimate_is_the_shrunk_mean_and_identity_when_off():
    mount = _mounts(3, 12.0)
    est = MountingEstimate(3, prior=10.0)
    assert np.allclose(est.rotations(), [1, 0, 0, 0])  # before any frame
    for _ in range(10):
        est.update(mount)
    half = _angles(est.rotations(), mount)  # as many frames as the prior: about half the angle
    assert np.all((half > 4.0) & (half < 8.0))
    for _ in range(990):
        est.update(-mount)  # the sign of a quaternion does not matter
    assert _angles(est.rotations(), mount).max() < 0.2
    est.reset()
    assert np.allclose(est.rotations(), [1, 0, 0, 0])
    off = MountingEstimate(3, prior=np.inf)
    off.update(mount)
    assert not off.active and np.allclose(off.rotations(), [1, 0, 0, 0])


@pytest.fixture(scope="module")
def jog(shared_data):
    motion = load_motion(shared_data / "hdm05" / "cut_amc" / JOG).in_units("m").resample(100.0)
    return motion, build_knowledge_base([motion], builtin_placements("bones"))


def test_a_known_mounting_is_recovered_on_the_motions_own_knowledge_base_and_push_equals_batch(jog):
    motion, kb = jog
    placements = builtin_placements("bones")
    names = placements.names
    mount = _mounts(len(names))
    quat = rotations.multiply(kb.quat, np.broadcast_to(mount, kb.quat.shape))
    settings = ReconstructionSettings(k=8, blend=4, threshold=10.0, search_mounting=1.0)
    rec = Reconstructor(kb, settings, skeleton=motion.skeleton, placements=placements)
    batch = rec.reconstruct(names, kb.acc, quat)
    estimate = rec.kinematic.mounting.rotations()
    truth = frame_features(kb.acc, kb.quat)[..., :6]

    def feature_error(q):  # what the search sees, per unit (the mounting's yaw on the hip is the heading: unseen)
        return np.sqrt(np.mean((frame_features(kb.acc, q)[..., :6] - truth) ** 2))

    assert feature_error(unmounted(quat, estimate)) < 0.6 * feature_error(quat)
    rec.reset()
    single = [rec.push(SensorFrame(names, kb.acc[t], quat[t])) for t in range(60)]
    assert all(np.allclose(a.joints, b.joints) for a, b in zip(single, batch[:60]))

    def error(results):
        truth = motion.joint_positions - motion.joint_positions[:, :1]
        return np.mean([np.linalg.norm((r.joints - r.joints[:1]) - truth[t], axis=1).mean()
                        for t, r in enumerate(results)])

    raw = Reconstructor(kb, ReconstructionSettings(k=8, blend=4, threshold=10.0), skeleton=motion.skeleton,
                        placements=placements).reconstruct(names, kb.acc, quat)
    assert error(batch) < error(raw)  # the search on corrected orientations finds the motion's own frames better


def test_a_robust_estimate_is_moved_less_by_an_outlying_frame():
    mount = _mounts(2, 10.0)
    outlier = _mounts(2, 90.0, seed=7)
    moved = {}
    for robust in (np.inf, 10.0):
        est = MountingEstimate(2, prior=5.0, robust=robust)
        for _ in range(50):
            est.update(mount)
        before = est.rotations()
        est.update(outlier)
        moved[robust] = _angles(est.rotations(), before)
    assert np.all(moved[10.0] < 0.2 * moved[np.inf])


def test_the_twist_weight_scales_the_orientations_y_axes_only():
    from app.core.reconstruction.sensor_features import FeatureScaling

    plain = FeatureScaling(orientation_spread=0.5, acceleration_spread=2.0)
    twisted = FeatureScaling(orientation_spread=0.5, acceleration_spread=2.0, twist_weight=0.25)
    assert np.allclose(twisted.channels[:3], plain.channels[:3]) and np.allclose(twisted.channels[6:], plain.channels[6:])
    assert np.allclose(twisted.channels[3:6], 0.25 * plain.channels[3:6])
    assert FeatureScaling(twist_weight=0.0).dimension(5) == 3 * 5 * 6  # the y axes left out of the vector
    # a strap turned about the limb (x) axis moves the twisted search vector less than the plain one
    quat = Rotation.random(4, random_state=2).as_quat(scalar_first=True)[None]
    strap = Rotation.from_rotvec([[0.3, 0.0, 0.0]] * 4).as_quat(scalar_first=True)
    acc = np.zeros((1, 4, 3))
    moved = {}
    for scaling in (plain, twisted):
        a, b = (window_vectors(frame_features(acc, q), scaling) for q in (quat, rotations.multiply(quat, strap)))
        moved[scaling.twist_weight] = np.linalg.norm(a - b)
    assert moved[0.25] < 0.5 * moved[1.0]
    assert ReconstructionSettings(twist_weight=0.5).describe().count("y axes 0.5") == 1
