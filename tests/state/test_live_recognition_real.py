"""Live recognition driven by a real recording: the Neura Sparse walk (Xsens MTw, pelvis and shanks only).

The take is 25 s at 100 Hz: standing still, walking from 11.19 s to 20.74 s (``data-list.csv``), standing.
The library is the demo performer's (two 8 s clips of each of six classes, one of them ``walk``), the units are
levelled by their mean gravity over the take, the feature set is v_â (pitch and roll of the acceleration).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from app.core.retrieval.settings import sensor_columns
from app.io.errors import MotionFileError
from app.io.library import MotionLibrary
from app.io.mtx.signals import recording_signals
from app.io.xsens.trial import load_device_mapping
from app.paths import resource
from app.state.capture.recognizer import LiveRecognizer
from app.experiments.validation.real_data import walking_window

CLASSES = ("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick")  # those of class_clip_library
WALK_PLACES = ("hip", "left_lower_leg", "right_lower_leg")


@pytest.fixture(scope="module")
def walk_folder(neura_walk):
    return neura_walk


@pytest.fixture(scope="module")
def demo_library(class_clip_library) -> MotionLibrary:
    """The demo library of the live benchmarks (``benchmarks/bench_live_recognition.py``): same clips, same seeds."""
    return MotionLibrary(class_clip_library)


def _feed(recognizer, signals, chunk=10, units=slice(None)):
    """The recording's samples in device-sized blocks (0.1 s), as the capture worker feeds them."""
    rankings = []
    for start in range(0, signals.n_frames, chunk):
        c = np.arange(start, min(start + chunk, signals.n_frames))
        rankings += recognizer.feed(c, signals.acc[c][:, units], signals.quat[c][:, units])
    return rankings


def test_the_real_walk_is_replayed_with_its_three_units_and_ranked_every_half_second(walk_folder, demo_library):
    """Cadence and sensors: one ranking per 0.5 s of the recording, from its first half second to its end, on the
    hip and shank columns of the library only; the other units of the take (thighs, ankles, feet) are on no place
    the library knows and change nothing when they are streamed too."""
    mapping = load_device_mapping(resource("devices", "neura_sparse.toml"))
    signals = recording_signals(walk_folder, mapping=mapping, level_s=0)
    assert signals.names == WALK_PLACES and signals.rate == 100.0 and signals.n_frames == 2503
    collection = demo_library.features("ahat")
    recognizer = LiveRecognizer(collection, demo_library.rate, signals.rate, signals.names)
    columns = sensor_columns("ahat", WALK_PLACES)
    record, first, frames = recognizer.snippets[0]
    document = collection.sequences[collection.records.index(record)]
    assert recognizer.matcher.d == 6 == len(columns)  # θ, φ of three units, not of five
    np.testing.assert_array_equal(recognizer.matcher.flat[:frames], document[first:first + frames][:, columns])
    rankings = _feed(recognizer, signals)
    library_frames = int(np.floor((signals.n_frames - 1) / signals.rate * demo_library.rate)) + 1
    assert len(rankings) == library_frames // 15 == 50
    np.testing.assert_allclose([r.stream_s for r in rankings], [0.5 * (k + 1) - 1 / 30 for k in range(50)])
    assert all(len(r.classes) == len(CLASSES) for r in rankings)

    all_units = _all_units(walk_folder, mapping)
    wide = LiveRecognizer(collection, demo_library.rate, 100.0, all_units.names)
    assert [all_units.names[k] for k in wide.units] == list(WALK_PLACES)
    assert [r.classes for r in _feed(wide, all_units)] == [r.classes for r in rankings]


def _all_units(folder, mapping):
    """Every unit of the take (hip and shanks levelled as in the replay, the others as mounted)."""
    from app.core.retrieval.calibration import level_to_library
    from app.io.mtx.signals import signals_from_recording
    from app.io.xsens.trial import read_xsens_trial
    recording, _ = level_to_library(read_xsens_trial(folder, mapping))
    return signals_from_recording(recording, recording.rate, len(recording.names), noise=None)


def test_while_the_subject_walks_the_walk_class_leads_and_while_standing_it_never_does(walk_folder, demo_library):
    """What the data shows (benchmarks/bench_live_real.py, the same library and settings): in the 18 updates whose
    window ends 0.5 s or more into the walk, ``walk`` is on top in 10 and among the three best in all 18; in the 25
    standing updates it is never on top (no class of the library stands still; the quiet starts of jumping_jack
    and squat clips win there).  Squat leads 7 walking updates (a knee bend tilts the shanks as a step does).
    So: walk leads more walking updates than any other class and at least a third of them, is among the three
    best in at least 80 % of them, and leads no standing update.  Wrong columns, a wrong rate or unlevelled units
    (the shank MTw sit upside down, 170 degrees off) break these."""
    signals = recording_signals(walk_folder, mapping=load_device_mapping(resource("devices", "neura_sparse.toml")),
                                level_s=0)
    recognizer = LiveRecognizer(demo_library.features("ahat"), demo_library.rate, signals.rate, signals.names)
    rankings = _feed(recognizer, signals)
    frames = walking_window(walk_folder)
    start, end = frames.start / signals.rate, frames.stop / signals.rate
    walking = [r for r in rankings if start + 0.5 <= r.stream_s <= end]
    standing = [r for r in rankings if r.stream_s < start or r.stream_s >= end + 3.0]
    assert len(walking) == 18 and len(standing) == 25
    tops = Counter(r.top for r in walking)
    assert tops["walk"] >= len(walking) / 3, tops
    assert tops["walk"] > max(n for c, n in tops.items() if c != "walk"), tops
    assert sum("walk" in [c for c, _ in r.classes[:3]] for r in walking) >= 0.8 * len(walking)
    assert not [r for r in standing if r.top == "walk"], Counter(r.top for r in standing)


def test_a_recording_without_the_librarys_places_or_orientation_is_refused_naming_it(walk_folder, tmp_path):
    with pytest.raises(MotionFileError, match="none of the body places .* with a device mapping"):
        recording_signals(walk_folder)  # the exports are named by device id
    with pytest.raises(MotionFileError, match="no such file"):
        recording_signals(tmp_path / "missing")
