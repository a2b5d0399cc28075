"""Live recognition without Qt: snippets of the library, rankings every step, the observable state."""

from types import SimpleNamespace

import numpy as np
import pytest

from app.core.placements import PAPER_SENSORS
from app.io.library.library import FeatureCollection
from app.state.capture.recognition import NO_LIBRARY, RecognitionState, choose_feature_set
from app.state.capture.recognizer import LiveRecognizer, RecognitionSettings


def _collection(rng, classes=("jump", "wave", "squat"), frames=90, d=15):
    """One document per class: a random walk of its own (30 Hz, the features of the paper's five sensors)."""
    records = [SimpleNamespace(label=c, name=f"{c}.c3d") for c in classes]
    sequences = [rng.normal(size=(frames, d)).cumsum(0) for _ in classes]
    return FeatureCollection("a", records, sequences, 30.0)


def test_the_top_class_follows_the_streamed_class_and_excerpts_point_into_it():
    rng = np.random.default_rng(3)
    collection = _collection(rng)
    recognizer = LiveRecognizer(collection, 30.0, 30.0, PAPER_SENSORS)
    assert len(recognizer.snippets) == 3 * len(range(0, 90 - 15 + 1, 4))  # 0.5 s snippets every 0.15 s
    for k, label in enumerate(("wave", "jump", "squat")):
        doc = collection.sequences[("jump", "wave", "squat").index(label)]
        rankings = recognizer.feed_frames(doc[20:80] + rng.normal(scale=0.01, size=(60, 15)))
        assert len(rankings) == 4  # 2 s at 30 Hz: one ranking per 0.5 s step
        last = rankings[-1]
        assert last.top == label and [c for c, _ in last.classes] == sorted(
            [c for c, _ in last.classes], key=dict(last.classes).get)
        hit = last.excerpts[0]
        assert hit.label == label and hit.document == f"{label}.c3d"
        assert 20 / 30 - 1e-9 <= hit.document_start_s < hit.document_end_s <= 80 / 30 + 1e-9
        assert -3.0 <= hit.stream_start_s <= hit.stream_end_s <= 0.0
        assert hit.stream_end_s > -0.5  # ends in the newest step
        assert last.stream_s == pytest.approx((60 * (k + 1) - 1) / 30)


def test_device_samples_in_any_chunks_give_the_same_rankings():
    rng = np.random.default_rng(5)
    collection = _collection(rng, frames=120)
    n = 400
    acc = rng.normal(size=(n, 5, 3)).cumsum(0) * 0.1 + np.array([0, 0, 9.81])
    quat = np.tile([1.0, 0, 0, 0], (n, 5, 1))
    results = []
    for cuts in ([], list(range(3, n, 7)), [1, 200, 399]):
        recognizer = LiveRecognizer(collection, 30.0, 100.0, PAPER_SENSORS)
        rankings = []
        for c, a, q in zip(np.split(np.arange(n), cuts), np.split(acc, cuts), np.split(quat, cuts)):
            rankings += recognizer.feed(c, a, q)
        results.append([(r.classes, r.counter) for r in rankings])
    assert len(results[0]) == 8 and results[0] == results[1] == results[2]  # 3.99 s: 120 frames, a step per 15


def test_units_off_the_librarys_places_are_left_out_and_none_is_an_error():
    rng = np.random.default_rng(0)
    collection = _collection(rng)
    recognizer = LiveRecognizer(collection, 30.0, 30.0, ["hip", "head", "right_lower_arm"])
    assert recognizer.units == [0, 2] and recognizer.matcher.d == 6
    with pytest.raises(ValueError, match="none of the units"):
        LiveRecognizer(collection, 30.0, 30.0, ["head"])
    with pytest.raises(ValueError, match="no documents"):
        LiveRecognizer(FeatureCollection("a", [], [], 30.0), 30.0, 30.0, PAPER_SENSORS)


def test_the_state_tells_listeners_about_the_newest_ranking_and_status_changes():
    state, heard = RecognitionState(RecognitionSettings(), history=3), []
    state.subscribe(lambda event, value: heard.append((event, value)))
    assert state.status == NO_LIBRARY
    rankings = [SimpleNamespace(n=k) for k in range(5)]
    state.publish(rankings[:2])
    state.publish([])
    state.publish(rankings[2:])
    assert heard == [("ranking", rankings[1]), ("ranking", rankings[4])] and list(state.history) == rankings[2:]
    state.set_status(NO_LIBRARY)
    state.set_status("ranking …")
    state.clear()
    assert heard[2:] == [("status", "ranking …"), ("ranking", None)] and not state.history
    assert choose_feature_set(["ghat", "ahat"]) == "ahat" and choose_feature_set(["a", "ghat"], "ghat") == "ghat"
    assert choose_feature_set([]) is None
