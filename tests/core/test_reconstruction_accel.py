"""The kinematic refinement's acceleration residual (real HDM05 motions; skip without them)."""

from __future__ import annotations

import numpy as np
import pytest

from app.core import rotations
from app.core.reconstruction import ReconstructionSettings, Reconstructor, SensorFrame, build_knowledge_base
from app.core.reconstruction.kinematic_refine import KinematicRefiner, matrices
from app.core.reconstruction.pose import local_rotations, root_global, yaw_quaternion
from app.core.reconstruction.synthesis import _exp
from app.core.virtual_sensors import virtual_sensors
from app.io.loader import load_motion
from app.io.placements import builtin_placements

KICK = "kickLFront1Reps/HDM_bd_kickLFront1Reps_001_120.amc"


@pytest.fixture(scope="module")
def kick(shared_data):
    motion = load_motion(shared_data / "hdm05" / "cut_amc" / KICK).in_units("m").resample(100.0)
    placements = builtin_placements("bones")
    sensors = virtual_sensors(motion, placements).sensors
    quat = np.stack([t.quat for t in sensors], axis=1)
    acc = np.stack([t.acc for t in sensors], axis=1)
    local = local_rotations(motion)
    return motion, placements, acc, quat, local, root_global(motion.skeleton, local[:, 0])


def _block(ref, local, root):
    o = ref._orientations(local, root)
    rot = np.stack([o[b] for b in ref.unknown])
    world = np.einsum("kij,kj->ik", rot[ref._bone_of], ref._axis)
    return o, ref.acceleration.block(o, ref.unknown, ref._bone_of, world)


def test_the_true_pose_reads_its_own_accelerations(kick):
    motion, placements, acc, quat, local, root = kick
    lag = 10
    ref = KinematicRefiner(motion.skeleton, placements, placements.names, acceleration_noise=1.0,
                           acceleration_lag=lag)
    term = ref.acceleration
    assert term.active and len(term.units) == 4  # every unit but the hip, relative to it
    residuals = []
    for t in range(len(acc)):
        yaw = 0.7 + 0.01 * t  # a turning heading frame: the history is kept in the world frame between frames
        term.begin(acc[t], matrices(quat[t]), yaw)
        o, block = _block(ref, local[t], rotations.multiply(yaw_quaternion(-yaw), root[t]))
        if block is not None:
            residuals.append(block[0])
        term.end(o, None)
    residuals = np.array(residuals)
    positions = np.array([term.positions(ref._orientations(local[t], root[t]))[0] for t in range(len(acc))])
    second = positions[2 * lag:] - 2 * positions[lag:-lag] + positions[:-2 * lag]  # the relative motion
    assert len(residuals) == len(acc) - 2 * lag
    # the accelerometers explain the units' motion relative to the hip (what is left: the differentiator's
    # smoothing); with gravity left in, or a sign wrong, the residual would be larger than the motion
    assert np.sqrt(np.mean(residuals ** 2)) < 0.2 * np.sqrt(np.mean(second ** 2))


def test_its_jacobian_is_the_residuals_derivative(kick):
    motion, placements, acc, quat, local, root = kick
    ref = KinematicRefiner(motion.skeleton, placements, placements.names, acceleration_noise=1.0)
    ref.acceleration._target = np.zeros((4, 3))
    t = 50
    current = np.vstack([root[t][None], local[t, ref.unknown[1:]]])

    def residual(cur):
        full = local[t].copy()
        full[ref.unknown[1:]] = cur[1:]
        return _block(ref, full, cur[0])[1]

    r0, jac = residual(current)
    eps, numeric = 1e-6, np.zeros_like(jac)
    for c in range(ref.n):
        step = np.zeros(ref.n)
        step[c] = eps
        numeric[:, c] = (residual(_exp(current, ref._member @ (step[:, None] * ref._axis)))[0] - r0) / eps
    assert np.abs(jac).max() > 0.3  # the thigh moves the shank unit by its lever (m per rad)
    assert np.allclose(jac, numeric, atol=1e-5)


def test_off_by_default_and_without_a_hip_unit(kick):
    motion, placements, acc, quat, local, root = kick
    assert not np.isfinite(ReconstructionSettings().acceleration_noise)  # the folds chose it off
    assert "acceleration residual" not in ReconstructionSettings().describe()
    assert "σ=1 m/s² over 50 frames" in ReconstructionSettings(acceleration_noise=1.0, acceleration_lag=50).describe()
    assert not KinematicRefiner(motion.skeleton, placements, placements.names).acceleration.active
    legs = ("left_lower_leg", "right_lower_leg", "left_lower_arm")
    assert not KinematicRefiner(motion.skeleton, placements, legs, acceleration_noise=1.0).acceleration.active


def test_the_reconstructor_with_the_residual_stays_causal_and_uses_it(kick):
    motion, placements, acc, quat, local, root = kick
    kb = build_knowledge_base([motion], placements)
    names = placements.names
    base = dict(k=8, blend=4, threshold=10.0)
    on = Reconstructor(kb, ReconstructionSettings(**base, acceleration_noise=0.3, acceleration_lag=3),
                       skeleton=motion.skeleton, placements=placements)
    off = Reconstructor(kb, ReconstructionSettings(**base), skeleton=motion.skeleton, placements=placements)
    batch = on.reconstruct(names, kb.acc, kb.quat)
    plain = off.reconstruct(names, kb.acc, kb.quat)
    on.reset()
    single = [on.push(SensorFrame(names, kb.acc[t], kb.quat[t])) for t in range(30)]
    assert all(np.allclose(a.joints, b.joints) for a, b in zip(single, batch[:30]))
    assert all(np.allclose(a.joints, b.joints) for a, b in zip(batch[:6], plain[:6]))  # before 2h frames: off
    assert max(np.abs(a.joints - b.joints).max() for a, b in zip(batch, plain)) > 1e-4  # then it acts


def test_the_clavicles_can_be_unknowns_too(kick):
    motion, placements, acc, quat, local, root = kick
    plain = KinematicRefiner(motion.skeleton, placements, placements.names)
    both = KinematicRefiner(motion.skeleton, placements, placements.names, two_dof=True)
    clavicles = {motion.skeleton.index(n) for n in ("lclavicle", "rclavicle")}
    assert not clavicles & set(plain.unknown) and clavicles <= set(both.unknown)
    assert both.n == plain.n + 4  # two dof axes each
    t = 40
    start = local[t].copy()
    start[list(clavicles)] = _exp(local[t, list(clavicles)], np.array([[0.0, 0.2, 0.1], [0.0, -0.1, 0.2]]))
    out, _ = both.refine(start, root[t], quat[t], np.stack([start, local[t]]), np.stack([root[t], root[t]]),
                         np.ones(2))
    assert np.allclose(np.linalg.norm(out, axis=1), 1.0)
    assert not np.allclose(out[list(clavicles)], start[list(clavicles)])  # they move (the prior lets them)
