"""The kinematic refinement's pose prior (app.core.reconstruction.pose_prior): diagonal and covariance forms."""

from __future__ import annotations

import numpy as np
import pytest

from app.core.placements import PAPER_SENSORS
from app.core.reconstruction import ReconstructionSettings, Reconstructor, build_knowledge_base
from app.core.reconstruction.kinematic_refine import KinematicRefiner
from app.core.reconstruction.pose import local_rotations, root_global
from app.core.reconstruction.pose_prior import prior_precision, temporal_rows
from app.io.loader import load_motion
from app.io.placements import builtin_placements

KICK = "kickLFront1Reps/HDM_bd_kickLFront1Reps_001_120.amc"


def _correlated(seed=0, k=40):
    """Neighbour tangents whose dofs 0 and 1 move together (1 = 0.8 × 0 plus a little), dof 2 on its own."""
    rng = np.random.default_rng(seed)
    a = rng.normal(scale=0.2, size=k)
    return np.stack([a, 0.8 * a + rng.normal(scale=0.02, size=k), rng.normal(scale=0.1, size=k)], 1)


def _conditioned(p, observed, sigma=1e-3):
    """The minimiser of ½ eᵀ P e + ½ (e_0 − observed)² / σ²: a unit fixes dof 0, the prior sets the rest."""
    h = p.copy()
    h[0, 0] += 1 / sigma ** 2
    rhs = np.zeros(len(p))
    rhs[0] = observed / sigma ** 2
    return np.linalg.solve(h, rhs)


def test_the_diagonal_prior_is_the_inverse_squared_spread_plus_floor():
    e, w = _correlated(), np.linspace(1, 2, 40)
    p = prior_precision(e, w, scale=2.0, floor=0.02)
    spread = np.sqrt((w / w.sum()) @ (e * e))
    assert np.allclose(p, np.diag(1 / (2.0 * (spread + 0.02)) ** 2))


def test_full_shrinkage_is_the_diagonal_prior_and_none_couples_the_dofs():
    e, w = _correlated(), np.ones(40)
    diagonal = prior_precision(e, w, 2.0, 0.02)
    assert np.allclose(prior_precision(e, w, 2.0, 0.02, "covariance", 1.0), diagonal)
    p = prior_precision(e, w, 2.0, 0.02, "covariance", 0.1)
    assert np.allclose(p, p.T) and np.all(np.linalg.eigvalsh(p) > 0)
    assert np.allclose(np.diag(np.linalg.inv(p)), 1 / np.diag(diagonal))  # the same per-dof scale
    assert abs(p[0, 1]) > 10 * abs(p[0, 2])  # the correlated pair is coupled, the independent dof hardly


def test_a_measured_dof_moves_its_correlated_neighbour_under_the_covariance_prior_only():
    e, w = _correlated(), np.ones(40)
    free = _conditioned(prior_precision(e, w, 2.0, 0.0), 0.3)
    assert abs(free[0] - 0.3) < 1e-3 and np.allclose(free[1:], 0)  # diagonal: dof 1 stays at the blend
    moved = _conditioned(prior_precision(e, w, 2.0, 0.0, "covariance", 0.05), 0.3)
    assert 0.8 * 0.3 * 0.8 < moved[1] < 0.8 * 0.3 * 1.1  # about the database's slope 0.8 (shrunk by 5 %)
    assert abs(moved[2]) < 0.2 * moved[1]  # an unrelated dof: only its sampling correlation


def test_a_dof_no_neighbour_moves_keeps_its_floor():
    e = _correlated()
    e[:, 2] = 0.0
    p = prior_precision(e, np.ones(40), 1.0, 0.02, "covariance", 0.2)
    assert np.isclose(p[2, 2], 1 / 0.02 ** 2) and np.allclose(p[2, :2], 0)


def test_bad_prior_settings_are_refused_by_name():
    with pytest.raises(ValueError, match="kind 'full'"):
        prior_precision(_correlated(), np.ones(40), 1.0, 0.02, "full")
    with pytest.raises(ValueError, match="shrinkage 1.5"):
        prior_precision(_correlated(), np.ones(40), 1.0, 0.02, "covariance", 1.5)


def test_the_settings_name_the_prior():
    assert "prior diagonal, floor 0.02 rad" in ReconstructionSettings(kinematic_prior_kind="diagonal").describe()
    text = ReconstructionSettings(kinematic_prior_kind="covariance", kinematic_prior_shrinkage=0.2).describe()
    assert "prior covariance (shrinkage 0.2), floor 0.02 rad" in text


def test_the_principal_prior_keeps_the_main_coupling_and_with_every_axis_is_the_covariance():
    e, w = _correlated(), np.ones(40)
    full = prior_precision(e, w, 2.0, 0.02, "covariance", 0.1)
    assert np.allclose(prior_precision(e, w, 2.0, 0.02, "principal", 0.1, axes=3), full)
    one = prior_precision(e, w, 2.0, 0.0, "principal", 0.05, axes=1)
    assert np.allclose(np.diag(np.linalg.inv(one)), np.diag(np.linalg.inv(prior_precision(e, w, 2.0, 0.0))))
    moved = _conditioned(one, 0.3)
    assert 0.8 * 0.3 * 0.8 < moved[1] < 0.8 * 0.3 * 1.1  # one axis: the thigh-with-shank of the example


def test_the_limbs_prior_couples_only_within_a_group():
    e, w = _correlated(), np.ones(40)
    same = prior_precision(e, w, 2.0, 0.02, "limbs", 0.1, groups=np.array([0, 0, 1]))
    assert abs(same[0, 1]) > 0 and np.allclose(same[:2, 2], 0)
    apart = prior_precision(e, w, 2.0, 0.02, "limbs", 0.1, groups=np.array([0, 1, 2]))
    assert np.allclose(apart, prior_precision(e, w, 2.0, 0.02))  # no shared group: the diagonal prior
    with pytest.raises(ValueError, match="groups"):
        prior_precision(e, w, 2.0, 0.02, "limbs", 0.1)


@pytest.fixture(scope="module")
def kick(shared_data):
    motion = load_motion(shared_data / "hdm05" / "cut_amc" / KICK).in_units("m").resample(100.0)
    local = local_rotations(motion)
    return motion, local, root_global(motion.skeleton, local[:, 0])


def test_the_refiners_groups_are_the_root_the_spine_and_each_limb(kick):
    motion = kick[0]
    ref = KinematicRefiner(motion.skeleton, builtin_placements("bones"), PAPER_SENSORS, prior_kind="limbs")
    group = {motion.skeleton.names[ref.unknown[i]]: g for i, g in zip(ref._bone_of, ref._groups)}
    assert group["lfemur"] == group["ltibia"] != group["rfemur"] == group["rtibia"]
    assert group["lhumerus"] == group["lradius"] == group["lwrist"] != group["rhumerus"]
    assert group["lowerback"] == group["thorax"] not in (group["root"], group["lhumerus"], group["lfemur"])
    assert len(set(group.values())) == 6


def test_a_separate_prior_set_is_used_and_the_same_set_changes_nothing(kick):
    motion, local, root = kick
    placements = builtin_placements("bones")
    t = 50
    neighbours = np.stack([local[t + d] for d in (-20, -10, 0, 10, 20)])
    roots = np.stack([root[t + d] for d in (-20, -10, 0, 10, 20)])
    w = np.ones(5)
    ref = KinematicRefiner(motion.skeleton, placements, PAPER_SENSORS, prior_kind="covariance", prior_shrinkage=0.3,
                           mounting_prior=np.inf)
    measured = ref.unit_orientations(local[t + 3], root[t + 3])
    start = local[t]  # the blend: the frame 3 frames before the measured one
    base = ref.refine(start, root[t], measured, neighbours, roots, w)
    ref.reset()
    same = ref.refine(start, root[t], measured, neighbours, roots, w, prior_set=(neighbours, roots, w))
    ref.reset()
    other = ref.refine(start, root[t], measured, neighbours, roots, w, prior_set=(neighbours[:2], roots[:2], w[:2]))
    assert np.allclose(base[0], same[0]) and np.allclose(base[1], same[1])
    assert not np.allclose(base[0], other[0], atol=1e-6)


def test_on_a_motions_own_neighbours_the_covariance_prior_recovers_the_unobserved_bones_better(kick):
    """Neighbours = the kick's frames 6-30 frames around the true one, units read off the true pose: the thighs,
    upper arms and back (no unit on them) come out closer to the truth with the covariance prior (about 7° -> 3°)."""
    from app.core.reconstruction.pose import blend_quaternions

    motion, local, root = kick
    placements, sk = builtin_placements("bones"), motion.skeleton
    unobserved = [sk.index(n) for n in ("lfemur", "rfemur", "lhumerus", "rhumerus", "lowerback", "thorax")]
    errors = {}
    for kind in ("diagonal", "covariance"):
        ref = KinematicRefiner(sk, placements, PAPER_SENSORS, noise=0.05, prior=2.0, smoothness=0.0, iterations=3,
                               mounting_prior=np.inf, prior_kind=kind, prior_shrinkage=0.2)
        err = []
        for t in range(40, len(local) - 40, 20):
            rows = np.array([t + d for d in range(-30, 31, 3) if abs(d) >= 6])
            w = np.full(len(rows), 1.0 / len(rows))
            blend, blend_root = blend_quaternions(local[rows], w), blend_quaternions(root[rows], w)
            ref.reset()
            out, _ = ref.refine(blend, blend_root, ref.unit_orientations(local[t], root[t]), local[rows], root[rows], w)
            err.append(np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(out[unobserved] * local[t, unobserved], -1)),
                                                         0, 1))).mean())
        errors[kind] = np.mean(err)
    assert errors["covariance"] < 0.7 * errors["diagonal"], errors


def test_temporal_rows_add_each_rows_own_motions_frames_around_it_with_its_weight():
    motion = np.array([0] * 10 + [1] * 10)
    rows, w = temporal_rows(motion, np.array([2, 11, 19]), np.array([1.0, 0.5, 0.2]), 4)
    assert list(rows[:3]) == [2, 11, 19] and list(w[:3]) == [1.0, 0.5, 0.2]
    got = sorted(zip(rows.tolist(), w.tolist()))
    assert got == sorted([(2, 1.0), (4, 1.0), (0, 1.0), (6, 1.0), (11, 0.5), (13, 0.5), (15, 0.5),
                          (19, 0.2), (17, 0.2), (15, 0.2)])  # never across motions (9, 7) or the ends (-2, 21)
    same, same_w = temporal_rows(motion, np.array([2, 11]), np.array([1.0, 0.5]), 0)
    assert list(same) == [2, 11] and list(same_w) == [1.0, 0.5]


def test_the_defaults_are_the_folds_choice_and_the_reconstructor_passes_the_prior_on(kick):
    s = ReconstructionSettings()  # docs/reconstruction.md, "The pose prior": no coupled form beat the diagonal
    assert (s.kinematic_prior_kind, s.kinematic_prior_floor, s.kinematic_prior_neighbours,
            s.kinematic_prior_reach) == ("diagonal", 0.02, 0, 0)
    motion = kick[0]
    placements = builtin_placements("bones")
    kb = build_knowledge_base([motion], placements)
    names, acc, quat = placements.names, kb.acc[:60], kb.quat[:60]
    poses = {}
    for kind in ("diagonal", "covariance"):
        settings = ReconstructionSettings(k=16, blend=8, threshold=10.0, kinematic_prior_kind=kind,
                                          kinematic_prior_shrinkage=0.2, kinematic_prior_reach=10)
        rec = Reconstructor(kb, settings, skeleton=motion.skeleton, placements=placements)
        assert (rec.kinematic.prior_kind, rec.kinematic.prior_shrinkage) == (kind, 0.2)
        poses[kind] = np.stack([r.local for r in rec.reconstruct(names, acc, quat)])
    assert np.all(np.isfinite(poses["covariance"]))
    assert not np.allclose(poses["diagonal"], poses["covariance"], atol=1e-4)  # the prior reaches the pose
