"""Settings, leave-one-actor-out validation, balanced libraries, sensor errors, levelling (app.core.retrieval)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.demo import NOISE_FREE, generate_clip
from app.core.features.pipeline import feature_matrix
from app.core.features.pitch_roll import gravity_direction
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.calibration import HDM05_UPRIGHT_UP, level_to_library
from app.core.retrieval.feedback import nearest, with_feedback
from app.core.retrieval.ranking import all_distances
from app.core.retrieval.sensor_errors import apply_residual, measured_residuals, wobble
from app.core.retrieval.settings import (BaseFeatures, RetrievalSettings, Standardiser, raw_sequence, sensor_columns,
                                         sequences)
from app.core.retrieval.simulation import QuerySimulation, simulate_mtx
from app.core.retrieval.validation import (Motions, _matrices, balanced_subset, choose, quick_grid, settings_grid,
                                           held_out_evaluation, query_distances, validate)

WALK = ("hip", "left_lower_leg", "right_lower_leg")


def test_sensor_columns_pick_the_body_places_in_the_order_asked():
    assert sensor_columns("a", WALK).tolist() == [0, 1, 2, 9, 10, 11, 12, 13, 14]
    assert sensor_columns("ghat", ("right_lower_leg", "hip")).tolist() == [8, 9, 0, 1]
    with pytest.raises(ValueError, match="unknown sensor"):
        sensor_columns("ghat", ("head",))


def _motion(rng, label: int, length: int) -> BaseFeatures:
    """Synthetic raw features: each class a different smooth curve, plus actor-independent noise."""
    t = np.linspace(0, 1, length)[:, None]
    angles = np.pi / 2 + 0.6 * np.sin(2 * np.pi * (label + 1) * t + np.arange(10)) + rng.normal(0, 0.05, (length, 10))
    acc = 3.0 * np.cos(2 * np.pi * (label + 1) * t + np.arange(15)) + rng.normal(0, 0.5, (length, 15))
    return BaseFeatures(120.0, {"a": acc, "ahat": angles + rng.normal(0, 0.2, angles.shape), "ghat": angles})


def _motions(seed=0, actors=("p", "q", "r", "s", "t"), classes=3, per=3) -> Motions:
    rng = np.random.default_rng(seed)
    labels, who, docs, queries = [], [], [], []
    for actor in actors:
        for label in range(classes):
            for _ in range(per):
                labels.append(f"c{label}")
                who.append(actor)
                docs.append(_motion(rng, label, int(rng.integers(60, 120))))
                queries.append(_motion(rng, label, int(rng.integers(60, 120))))
    return Motions(np.array(labels), np.array(who), docs, queries)


def test_standardiser_uses_the_training_documents_and_weights_blocks():
    motions = _motions()
    settings = RetrievalSettings(sets=("ghat", "a"), weights=(1.0, 0.5), standardise=True)
    raw = [raw_sequence(b, settings) for b in motions.documents]
    fitted = Standardiser.fit(raw, settings)
    x = fitted.apply(np.vstack(raw), settings)
    assert x.dtype == np.float32 and x.shape[1] == 25
    np.testing.assert_allclose(x[:, :10].std(axis=0), 1.0, rtol=1e-4)
    np.testing.assert_allclose(x[:, 10:].std(axis=0), 0.5, rtol=1e-4)  # v_a block weighted by 0.5
    with_derivative = replace(settings, derivative=0.1)
    assert Standardiser.fit(raw, with_derivative).apply(raw[0], with_derivative).shape[1] == 50


def test_n_plus_m_from_the_shared_kernel_run_equals_its_own():
    motions = _motions()
    settings = RetrievalSettings(sets=("ghat",), rate=15.0)
    shared = _matrices(settings, motions.documents[:12], motions.queries[:5], ["none", "n_plus_m"])
    standardiser = Standardiser.fit([raw_sequence(b, settings) for b in motions.documents[:12]], settings)
    seq = lambda bases: [standardiser.apply(raw_sequence(b, settings), settings) for b in bases]  # noqa: E731
    direct = all_distances(seq(motions.queries[:5]), seq(motions.documents[:12]), normalization="n_plus_m")
    np.testing.assert_allclose(shared["n_plus_m"], direct, rtol=1e-5)


def test_validation_sees_the_database_actors_only_and_chooses_per_option():
    motions = _motions()
    database = motions.of_actors(["p", "q", "r"])
    grid = quick_grid()
    candidates = validate(grid, database)
    assert len(candidates) == len(grid) == 24
    assert all(len(c.fold_scores) == 3 and 0 < c.score <= 1 for c in candidates)
    chosen = choose(candidates)
    assert set(chosen) == {"v_a", "v_â", "v_ĝ", "best"}
    assert chosen["best"].score == max(c.score for c in candidates)
    # different query actors (other data entirely) cannot change what was chosen
    other = _motions(seed=1)
    mixed = Motions(motions.labels, motions.actors,
                    database.documents + other.of_actors(["s", "t"]).documents,
                    database.queries + other.of_actors(["s", "t"]).queries)
    again = choose(validate(grid, mixed.of_actors(["p", "q", "r"])))
    assert again["best"].settings == chosen["best"].settings
    result = held_out_evaluation(chosen["best"].settings, database, motions.of_actors(["s", "t"]))
    assert result.max_f.shape == (18,) and result.mean_max_f > 0.5  # three distinct classes: far above chance


def test_the_grid_states_every_axis_and_stacked_sets_are_standardised():
    grid = settings_grid(WALK)
    assert len(grid) == len(set(grid)) == 264 * 17  # 17 feedback choices (off, 4 m x 4 weights)
    assert all(s.standardise for s in grid if len(s.sets) > 1)
    assert all(s.sensors == WALK for s in grid)
    assert grid[0] == RetrievalSettings(sets=("a",), sensors=WALK)  # the classical setting leads


def test_balanced_subset_keeps_ten_per_class_round_robin_and_flags_small_classes():
    labels = np.array(["big"] * 30 + ["small"] * 7)
    actors = np.array((["x"] * 20 + ["y"] * 10) + ["x"] * 4 + ["y"] * 3)
    kept, short = balanced_subset(labels, actors, per_class=10, seed=3)
    assert (labels[kept] == "big").sum() == 10 and (labels[kept] == "small").sum() == 7
    assert short == {"small": 7}
    assert (actors[kept][labels[kept] == "big"] == "y").sum() == 5  # round robin over the actors


def test_mounting_uniform_along_the_limb_and_wobble_have_the_stated_sizes():
    virtual = generate_clip("squat", seed=2, duration=4.0, rate=120.0).truth_inertial_rate
    setup = QuerySimulation(angle_deg=15.0, angle_uniform=True, offset_m=0.0, along_m=0.05, noise=NOISE_FREE)
    _, mounting = simulate_mtx(virtual, np.random.default_rng(1), setup)
    for tilt, offset in mounting.values():
        assert np.degrees(Rotation.from_quat(tilt, scalar_first=True).magnitude()) <= 15.0 + 1e-9
        assert abs(offset[0]) <= 0.05 and np.allclose(offset[1:], 0.0)
    assert "uniform in ±15°" in setup.describe() and "±5 cm" in setup.describe()
    tilt, shift = wobble(np.random.default_rng(0), 20000, 100.0, 3.0, 0.005, 4.0)
    rms_deg = np.degrees(np.sqrt(np.mean(Rotation.from_quat(tilt, scalar_first=True).magnitude() ** 2)))
    assert rms_deg == pytest.approx(3.0, rel=0.1)
    assert np.sqrt(np.mean(np.sum(shift ** 2, axis=1))) == pytest.approx(0.005, rel=0.1)
    wobbly = QuerySimulation(angle_deg=0.0, offset_m=0.0, wobble_deg=3.0, wobble_m=0.005, noise=NOISE_FREE)
    moved, _ = simulate_mtx(virtual, np.random.default_rng(2), wobbly)
    calm, _ = simulate_mtx(virtual, np.random.default_rng(2), replace(wobbly, wobble_deg=0.0, wobble_m=0.0))
    differs = np.degrees(np.abs(feature_matrix(moved, "ghat") - feature_matrix(calm, "ghat")))
    assert 0.5 < np.sqrt(np.mean(differs ** 2)) < 5.0


def test_residuals_measured_on_a_wobbling_twin_come_back_and_replay():
    virtual = generate_clip("squat", seed=4, duration=6.0, rate=100.0).truth_inertial_rate
    setup = QuerySimulation(angle_deg=30.0, offset_m=0.0, wobble_deg=4.0, noise=NOISE_FREE)
    real, _ = simulate_mtx(virtual, np.random.default_rng(7), setup)  # a strapped-on twin: mounting + wobble
    residuals = measured_residuals(real, virtual.resample(100.0))
    assert set(residuals) == set(PAPER_SENSORS)
    for r in residuals.values():
        assert r.rms_deg == pytest.approx(4.0, rel=0.35)  # the wobble, not the 30° constant mounting
    track = virtual.sensor("hip")
    assert apply_residual(track, 100.0, residuals["hip"], 0.0, np.random.default_rng(0)) is track
    replayed = apply_residual(track, 100.0, residuals["hip"], 1.0, np.random.default_rng(0))
    angle = (Rotation.from_quat(track.quat, scalar_first=True).inv()
             * Rotation.from_quat(replayed.quat, scalar_first=True)).magnitude()
    assert np.degrees(np.sqrt(np.mean(angle ** 2))) == pytest.approx(residuals["hip"].rms_deg, rel=0.2)


def test_levelling_turns_the_mean_up_direction_onto_the_library_axis():
    virtual = generate_clip("squat", seed=1, duration=4.0, rate=100.0).truth_inertial_rate
    turned, _ = simulate_mtx(virtual, np.random.default_rng(3),
                             QuerySimulation(angle_deg=120.0, offset_m=0.0, noise=NOISE_FREE))
    levelled, angles = level_to_library(turned)
    assert set(angles) == set(PAPER_SENSORS) and all(0 <= a <= 180 for a in angles.values())
    for name in PAPER_SENSORS:
        up = gravity_direction(levelled.sensor(name).quat).mean(axis=0)
        np.testing.assert_allclose(up / np.linalg.norm(up), HDM05_UPRIGHT_UP[name], atol=1e-6)


def test_feedback_adds_the_mean_distance_to_the_nearest_documents():
    rng = np.random.default_rng(0)
    dq = rng.uniform(1, 2, (4, 6))
    dd = rng.uniform(0.5, 1.5, (6, 6))
    np.fill_diagonal(dd, 0.0)
    out = with_feedback(dq, dd, 2, 0.5)
    for q in range(4):
        top = np.argsort(dq[q], kind="stable")[:2]
        for x in range(6):
            assert out[q, x] == pytest.approx(dq[q, x] + 0.5 * (dd[top[0], x] + dd[top[1], x]) / 2)
    # rows per query (what one query computes) give the same as the whole document matrix
    rows = dd[nearest(dq, 2)]
    np.testing.assert_array_equal(with_feedback(dq, rows, 2, 0.5), out)
    np.testing.assert_array_equal(with_feedback(dq[1], rows[1:2], 2, 0.5), out[1])
    # m = 1 keeps the nearest document first; weight 0 or m 0 is plain ranking
    assert np.all(np.argmin(with_feedback(dq, dd, 1, 4.0), axis=1) == np.argmin(dq, axis=1))
    np.testing.assert_array_equal(with_feedback(dq, dd, 0, 0.0), dq)
    with pytest.raises(ValueError, match="1 to 6"):
        with_feedback(dq, dd, 7, 1.0)
    with pytest.raises(ValueError, match="both positive, or both 0"):
        RetrievalSettings(feedback=2)


def test_one_query_with_feedback_equals_its_row_of_the_matrix_evaluation():
    motions = _motions()
    docs, queries = motions.documents[:15], motions.queries[:3]
    s = RetrievalSettings(sets=("ghat",), standardise=True, normalization="n_plus_m", feedback=2, feedback_weight=1.0)
    matrices, doc_matrices = _matrices(s, docs, queries, ["n_plus_m"], documents_too=True)
    expected = with_feedback(matrices["n_plus_m"], doc_matrices["n_plus_m"], 2, 1.0)
    for k, base in enumerate(queries):
        np.testing.assert_allclose(query_distances(s, docs, raw_sequence(base, s)), expected[k], rtol=1e-6)
    # the document matrix is DTW under the same settings
    standardiser = Standardiser.fit([raw_sequence(b, s) for b in docs], s)
    d_seq = sequences(docs, s, standardiser)
    np.testing.assert_allclose(doc_matrices["n_plus_m"], all_distances(d_seq, d_seq, normalization="n_plus_m"),
                               rtol=1e-5)


def test_the_grid_has_a_feedback_axis_and_validation_scores_it_from_shared_runs():
    grid = settings_grid()
    assert len(grid) == 264 * 17 and grid[0].feedback == 0
    assert {(s.feedback, s.feedback_weight) for s in grid} >= {(0, 0.0), (1, 0.5), (5, 4.0)}
    motions = _motions()
    database = motions.of_actors(["p", "q", "r"])
    small = quick_grid()
    candidates = {c.settings: c.score for c in validate(small, database)}
    assert len(candidates) == 24
    with_fb = [s for s in small if s.feedback]
    # each feedback setting scored on its own gives the score the shared run gave it
    for s in with_fb[:2]:
        alone = validate([s], database)[0].score
        assert alone == pytest.approx(candidates[s])
    # held-out evaluation applies the feedback: it differs from the same setting without
    s = with_fb[-1]
    queries = motions.of_actors(["s", "t"])
    plain = held_out_evaluation(replace(s, feedback=0, feedback_weight=0.0), database, queries)
    fed = held_out_evaluation(s, database, queries)
    assert not np.allclose(plain.max_f, fed.max_f) or plain.mean_max_f == 1.0
