"""Live recognition's "nothing known": thresholds calibrated on held-out performers, decisions, the read-outs."""

import numpy as np
import pytest

from app.core.placements import PAPER_SENSORS
from app.state.capture.heldout import calibrate_on_demo, make_take, run_take, update_truth
from app.state.capture.recognizer import LiveRecognizer, RecognitionSettings
from app.state.capture.rejection import REST, Decision, Rejection, calibrate_thresholds

KNOWN = ("rotate_arms", "jumping_jack", "squat", "punch")  # walk: between motions; kick: not in the library


def test_thresholds_hold_the_false_alarm_rate_on_their_negatives_and_name_the_lowest_ratio():
    rng = np.random.default_rng(0)
    negatives = {"a": rng.uniform(1, 2, 400), "b": rng.uniform(5, 9, 400)}
    rejection = calibrate_thresholds(negatives, 0.05)
    named = (negatives["a"] < rejection.thresholds["a"]) | (negatives["b"] < rejection.thresholds["b"])
    assert named.mean() == pytest.approx(rejection.measured) and 0.03 < rejection.measured <= 0.05
    assert 1.0 < rejection.thresholds["a"] < 1.2 and 5.0 < rejection.thresholds["b"] < 5.6
    assert rejection.decide([("a", 0.5), ("b", 4.0)]).label == "a"  # 0.5/1.1 is further under than 4/5.x
    assert rejection.decide([("a", 0.8), ("b", 1.0)]).label == "b"  # 1/5.x further still
    assert rejection.decide([("a", 1.5), ("b", 2.0)]).label == "b"  # only b under its threshold
    nothing = rejection.decide([("a", 3.0), ("b", 9.5)])
    assert not nothing.known and nothing.best == "a" and nothing.text().startswith("nothing known (best: a, cost 3 >")
    assert not rejection.decide([("a", 0.5)], rest=0.4).known  # standing still matches better than any class
    assert Decision("a", "a", 0.5, 1.1).text() == "a (cost 0.5 < threshold 1.1)"


def test_calibration_refuses_nothing_to_calibrate_on():
    with pytest.raises(ValueError, match="no classes"):
        calibrate_thresholds({})
    with pytest.raises(ValueError, match="no negative updates"):
        calibrate_thresholds({"a": []})


@pytest.fixture(scope="module")
def recognizer_and_take(class_clip_library):
    """The fixture library without walk and kick, calibrated on performers 21-23, and performer 41's take (never
    calibrated on): squat, walk, kick, each with standing before and after."""
    from app.io.library import MotionLibrary
    from app.io.library.library import FeatureCollection

    library = MotionLibrary(class_clip_library)
    full = library.features("a")
    keep = [k for k, r in enumerate(full.records) if r.label in KNOWN]
    collection = FeatureCollection("a", [full.records[k] for k in keep], [full.sequences[k] for k in keep], full.rate)

    def make():
        return LiveRecognizer(collection, library.rate, 100.0, PAPER_SENSORS, RecognitionSettings())

    rejection = calibrate_on_demo(make, KNOWN, exclude=("kick",))  # the app's seeds, 21-23
    recognizer = make()
    recognizer.rejection = rejection
    take = make_take(41, ("squat", "walk", "kick"))
    return rejection, run_take(recognizer, take), take


def _named(rankings, take, kind):
    said = [(r.named, update_truth(take, r.stream_s, KNOWN, ("walk",))) for r in rankings]
    return [(named, truth[1]) for named, truth in said if truth is not None and truth[0] == kind]


def test_standing_still_and_walking_between_motions_say_nothing_known(recognizer_and_take):
    rejection, rankings, take = recognizer_and_take
    assert set(rejection.thresholds) == set(KNOWN) and "performers 21" in rejection.source
    standing, walking = _named(rankings, take, "standing"), _named(rankings, take, "between")
    assert len(standing) >= 10 and len(walking) >= 5
    assert sum(n is None for n, _ in standing) >= 0.9 * len(standing), standing
    # walking right after a squat can still name squat at times (4 of 9 updates did with a 20 % standing reference;
    # the rate over performers is the benchmark's, bench_live_rejection.py): most of them say nothing known
    assert sum(n is None for n, _ in walking) > 0.5 * len(walking), walking
    assert all(r.decision is not None and REST not in dict(r.classes) for r in rankings)


def test_a_motion_not_in_the_library_says_nothing_known_and_a_known_one_is_named(recognizer_and_take):
    _rejection, rankings, take = recognizer_and_take
    kick, squat = _named(rankings, take, "unknown"), _named(rankings, take, "known")
    assert len(kick) >= 5 and sum(n is None for n, _ in kick) >= 0.75 * len(kick), kick
    assert len(squat) >= 3 and sum(n == "squat" for n, _ in squat) >= 0.6 * len(squat), squat


def test_a_rejection_without_a_threshold_for_the_best_class_names_nothing():
    rejection = Rejection({"a": 1.0}, 0.05, 0.04, 100, "test")
    decision = rejection.decide([("z", 0.1), ("a", 2.0)])
    assert not decision.known and decision.best == "z" and "nothing known (best: z" in decision.text()
