"""Ranking, evaluation, library features and simulated MTx queries (app.core.retrieval)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.demo import NOISE_FREE, generate_clip
from app.core.dtw import distance_matrix
from app.core.features.library_rate import to_rate
from app.core.features.pipeline import fill_gaps, retrieval_features
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.evaluation import class_order, evaluate
from app.core.retrieval.hdm05 import abbreviations, paper_value
from app.core.retrieval.ranking import all_distances, rank
from app.core.retrieval.simulation import QuerySimulation, remounted, simulate_mtx


def _walks(rng, n, length_range=(20, 60), d=4):
    return [np.cumsum(rng.normal(size=(rng.integers(*length_range), d)), axis=0).astype(np.float32)
            for _ in range(n)]


@pytest.mark.parametrize("normalization", ["none", "path_length", "n_plus_m"])
def test_rank_equals_brute_force(normalization):
    rng = np.random.default_rng(3)
    docs = _walks(rng, 40)
    query = docs[5] + rng.normal(0, 0.3, size=docs[5].shape).astype(np.float32)
    result = rank(query, docs, k=7, normalization=normalization)
    brute = distance_matrix([query], docs, normalization=normalization)[0]
    order = np.argsort(brute, kind="stable")[:7]
    assert result.indices.tolist() == order.tolist()
    np.testing.assert_allclose(result.distances, brute[order], rtol=1e-5)
    assert result.stats.n_documents == 40


def test_all_distances_uses_the_store_precision():
    rng = np.random.default_rng(1)
    docs = _walks(rng, 5)
    queries = [d.astype(np.float64) for d in docs[:2]]
    out = all_distances(queries, docs)
    assert out.dtype == np.float64 and out.shape == (2, 5)
    np.testing.assert_allclose(out, distance_matrix([q.astype(np.float32) for q in queries], docs), rtol=0)
    assert out[0, 0] == 0 and out[1, 1] == 0


def test_evaluate_on_a_hand_checked_case():
    # Library A A B B C; queries A and B.  Distances give the rankings
    # A query: A(0) B(2) A(1) C(4) B(3);  B query: B(3) B(2) C(4) A(0) A(1)
    docs = ["A", "A", "B", "B", "C"]
    distances = np.array([[0.1, 0.3, 0.2, 0.5, 0.4],
                          [0.4, 0.5, 0.2, 0.1, 0.3]])
    result = evaluate(distances, ["A", "B"], docs, top=2)
    assert result.classes.tolist() == ["A", "B", "C"]
    np.testing.assert_allclose(result.confusion, [[0.5, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    assert result.true_matches.tolist() == [1, 2]
    assert result.true_match_distribution.tolist() == [0, 1, 1]
    # A: P/R at ranks 1..5 = (1, 1/2), (1/2, 1/2), (2/3, 1) ... F = 2/3, 1/2, 0.8 -> max 0.8
    # B: ranks 1, 2 are both B: F_2 = 1
    np.testing.assert_allclose(result.max_f, [0.8, 1.0])
    np.testing.assert_allclose(result.class_max_f, [0.8, 1.0])
    assert result.mean_max_f == pytest.approx(0.9)
    with pytest.raises(ValueError, match="distances must be"):
        evaluate(distances[:, :4], ["A", "B"], docs)


def test_class_order_puts_query_classes_first():
    assert class_order(["b", "a"], ["c", "a", "b", "d"]).tolist() == ["a", "b", "c", "d"]
    assert class_order(["d"], ["c", "a", "d"]).tolist() == ["d", "a", "c"]


def test_fill_gaps_interpolates_and_reports_the_share():
    values = np.array([[0.0, 1.0], [np.nan, 2.0], [2.0, np.nan], [3.0, 4.0]])
    filled, fraction = fill_gaps(values)
    np.testing.assert_allclose(filled, [[0, 1], [1, 2], [2, 3], [3, 4]])
    assert fraction == 0.5
    with pytest.raises(ValueError, match="column 1"):
        fill_gaps(np.array([[0.0, np.nan], [1.0, np.nan]]))


def test_to_rate_keeps_slow_content_and_removes_what_would_alias():
    rate_in = 120.0
    t = np.arange(1200) / rate_in
    slow = np.sin(2 * np.pi * 1.0 * t)
    fast = np.sin(2 * np.pi * 25.0 * t)  # above the 15 Hz Nyquist of 30 Hz
    out = to_rate(np.column_stack([slow, fast]), rate_in, 30.0)
    assert out.shape == (int((1200 - 1) * 30 / 120) + 1, 2)
    t_out = np.arange(len(out)) / 30.0
    inner = slice(30, -30)  # away from the filter's ends
    np.testing.assert_allclose(out[inner, 0], np.sin(2 * np.pi * t_out[inner]), atol=0.02)
    assert np.abs(out[inner, 1]).max() < 0.02
    assert to_rate(np.ones((1, 3)), 120.0, 30.0).shape == (1, 3)


def test_retrieval_features_of_a_clip():
    take = generate_clip("squat", seed=0, duration=4.0)
    values, gaps = retrieval_features(take.truth_inertial_rate, "ghat", 30.0)
    assert values.dtype == np.float32 and values.shape == (121, 10) and gaps == 0.0


def test_simulated_mtx_without_errors_matches_the_virtual_sensors():
    from app.io.loader import sensors_of  # virtual sensors of the clip's markers (same filter as the remount)
    virtual = sensors_of(generate_clip("rotate_arms", seed=1, duration=4.0).markers)
    quiet = QuerySimulation(rate=100.0, angle_deg=0.0, offset_m=0.0, noise=NOISE_FREE)
    recording, mounting = simulate_mtx(virtual, np.random.default_rng(0), quiet)
    assert recording.rate == 100.0 and recording.names == virtual.names
    expected = virtual.resample(100.0)
    for name in PAPER_SENSORS:
        dot = np.abs(np.sum(recording.sensor(name).quat * expected.sensor(name).quat, axis=1))  # q ~ -q
        np.testing.assert_allclose(dot, 1.0, atol=1e-9)
        np.testing.assert_allclose(mounting[name][1], 0.0)
        # the acceleration is re-derived from the positions with the same filter: the same values,
        # except where the MTx saturates at its ±50 m/s² full scale
        acc = expected.sensor(name).acc
        inside = (np.abs(acc) < 50.0).all(axis=1)
        np.testing.assert_allclose(recording.sensor(name).acc[inside], acc[inside], atol=1e-6)
        assert np.abs(recording.sensor(name).acc).max() <= 50.0


def test_simulated_mounting_error_has_the_stated_size():
    virtual = generate_clip("squat", seed=2, duration=4.0, rate=120.0).truth_inertial_rate
    setup = QuerySimulation(angle_deg=4.0, offset_m=0.03, noise=NOISE_FREE)
    recording, mounting = simulate_mtx(virtual, np.random.default_rng(5), setup)
    expected = virtual.resample(100.0)
    for name, (tilt, offset) in mounting.items():
        assert np.degrees(Rotation.from_quat(tilt, scalar_first=True).magnitude()) == pytest.approx(4.0)
        assert np.linalg.norm(offset) == pytest.approx(0.03)
        q_true = Rotation.from_quat(expected.sensor(name).quat, scalar_first=True)
        q_sim = Rotation.from_quat(recording.sensor(name).quat, scalar_first=True)
        np.testing.assert_allclose(np.degrees((q_true.inv() * q_sim).magnitude()), 4.0, atol=1e-6)
        # the MTx outputs no position; the remounted unit (before noise) sits 3 cm from the nominal one
        moved = remounted(virtual.sensor(name), virtual.rate, tilt, offset).position - virtual.sensor(name).position
        np.testing.assert_allclose(np.linalg.norm(moved, axis=1), 0.03, atol=1e-9)
    assert "4° about a random axis and 3 cm" in setup.describe()


def test_noise_makes_queries_differ_from_their_virtual_sensors():
    virtual = generate_clip("punch", seed=0, duration=4.0, rate=120.0).truth_inertial_rate
    a, _ = simulate_mtx(virtual, np.random.default_rng(0))
    b, _ = simulate_mtx(virtual, np.random.default_rng(1))
    assert not np.allclose(a.sensor("hip").acc, b.sensor("hip").acc)


def test_abbreviations_and_paper_values():
    codes = abbreviations(["squat1Reps", "sneak2StepsLStart", "rotate_arms", "squat", "jogLeftCircle4StepsRstart"])
    assert codes == {"squat1Reps": "S1", "sneak2StepsLStart": "S2", "rotate_arms": "RA", "squat": "SQ",
                     "jogLeftCircle4StepsRstart": "JL"}
    assert len(set(abbreviations(["ab", "ab_cd", "aB"]).values())) == 3
    assert paper_value("rotateArmsBothBackward1Reps", "ghat") == 0.64
    assert paper_value("jogLeftCircle4StepsRstart", "a") is None
    assert paper_value("squat1Reps", "ghat") is None


def test_rank_strategies_agree_and_auto_follows_the_measurements():
    from app.core.dtw import DtwLibrary
    from app.core.retrieval.ranking import choose_strategy, rank
    rng = np.random.default_rng(7)
    docs = [np.cumsum(rng.normal(size=(int(rng.integers(20, 60)), 10)), axis=0) for _ in range(40)]
    query = np.cumsum(rng.normal(size=(35, 10)), axis=0)
    pruned = rank(query, docs, 7, strategy="pruned")
    exhaustive = rank(query, docs, 7, strategy="exhaustive")
    assert pruned.indices.tolist() == exhaustive.indices.tolist()
    np.testing.assert_allclose(pruned.distances, exhaustive.distances, rtol=1e-12)
    assert exhaustive.stats.dtw_completed == 40
    assert choose_strategy(DtwLibrary(docs)) == "exhaustive"  # few short documents
    long_docs = [np.zeros((200, 2))] * 1000
    assert choose_strategy(DtwLibrary(long_docs)) == "pruned"
    with pytest.raises(ValueError, match="strategy"):
        rank(query, docs, 3, strategy="fast")
