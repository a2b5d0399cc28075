"""The reconstruction evaluation's metrics, aggregation and subset figure (app.experiments.reconstruction)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from app.experiments.reconstruction.benchmark import SUBSETS, aggregate, write_subset_figure
from app.experiments.reconstruction.metrics import angle_errors, jitter, nearest_poses, position_errors
from app.experiments.reconstruction.runner import Score


def test_position_and_angle_errors():
    truth = np.zeros((2, 3, 3))
    estimate = truth.copy()
    estimate[1, :, 0] = 0.1  # every joint 10 cm off in frame 1
    assert np.allclose(position_errors(estimate, truth), [0.0, 0.1])
    q_true = np.tile([1.0, 0.0, 0.0, 0.0], (1, 3, 1))
    q_est = q_true.copy()
    q_est[0, 1] = Rotation.from_rotvec([0, 0, 0.3]).as_quat(scalar_first=True)
    q_est[0, 2] = -Rotation.from_rotvec([0.6, 0, 0]).as_quat(scalar_first=True)  # the sign does not count
    rotating = np.array([False, True, True])
    assert np.allclose(angle_errors(q_est, q_true, rotating), [0.45])


def test_jitter_is_the_mean_jerk():
    t = np.arange(50) / 100.0
    joints = np.zeros((50, 1, 3))
    joints[:, 0, 0] = t ** 3  # d³/dt³ = 6 everywhere
    assert np.isclose(jitter(joints, 100.0), 6.0)
    assert np.isnan(jitter(joints[:3], 100.0))


def test_nearest_poses_is_the_closest_in_joint_positions():
    rng = np.random.default_rng(0)
    candidates = rng.normal(size=(300, 4, 3))
    queries = candidates[[7, 123]] + 0.001
    assert list(nearest_poses(candidates, queries, chunk=1)) == [7, 123]


def _score(config, method, label, frames, position, angle=0.0):
    return Score(config, method, "m", label, "tr", frames, position * frames, angle * frames, 1.0)


def test_aggregate_weights_classes_by_frames():
    scores = [_score("c", "reconstruction", "a", 10, 0.10), _score("c", "reconstruction", "b", 30, 0.20),
              _score("baseline", "oracle", "a", 10, 0.05), _score("other", "reconstruction", "a", 10, 9.0)]
    overall = aggregate(scores, "c")
    assert np.isclose(overall[("overall", "reconstruction")][0], 17.5)  # (10·10 + 30·20) / 40 cm
    assert np.isclose(overall[("overall", "oracle")][0], 5.0)
    per_class = aggregate(scores, "c", key=lambda s: s.label)
    assert np.isclose(per_class[("a", "reconstruction")][0], 10.0)


def test_subset_figure_is_written(tmp_path):
    scores = [_score("baseline", "oracle", "a", 10, 0.07), _score("baseline", "mean pose", "a", 10, 0.3)]
    for n, name in enumerate(SUBSETS):
        for kind in ("orientation + acceleration", "acceleration only"):
            for method in ("reconstruction", "nearest"):
                scores.append(_score(f"{name}, {kind}", method, "a", 10, 0.1 + 0.02 * n))
    path = write_subset_figure(scores, tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
