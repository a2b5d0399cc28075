"""A real recording played as a live device (``app.state.capture.replay``): the host path of a USB device."""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.io.errors import MotionFileError
from app.io.xsens.trial import load_device_mapping
from app.paths import resource
from app.state.capture import device as dev
from app.state.capture.replay import ReplayDevice


@pytest.fixture(scope="module")
def walk(neura_walk):
    return neura_walk


def test_a_pass_starts_at_the_recordings_first_sample_even_after_the_device_streamed(walk):
    """The device streams from its set-up on (as after a missed WakeUp); start_pass rewinds it to sample 0 and
    says where that sample is in the buffer: the samples from there are the recording's, in order."""
    replay = ReplayDevice(walk, mapping=load_device_mapping(resource("devices", "neura_sparse.toml")), level_s=0,
                          speed=4)
    assert replay.places == ("hip", "left_lower_leg", "right_lower_leg") and replay.device_rate == 400.0
    session = dev.connect(dev.CaptureRequest(replay.port, None, None, replay.device_rate))
    try:
        assert [replay.mapping()[f"{d:08X}"] for d in session.info.device_ids] == list(replay.places)
        time.sleep(0.3)  # the device has streamed a hundred samples or so of the recording by now
        before = int(session.buffer.snapshot(last=1).counter[-1])
        first = replay.start_pass(session.buffer)
        assert first > before > 0
        while session.buffer.snapshot(last=1).counter[-1] < first + 200:
            time.sleep(0.05)
        block = session.buffer.snapshot()
    finally:
        session.close()
        replay.stop()
    taken = (block.counter >= first) & (block.counter < first + 200)
    assert np.array_equal(block.counter[taken], first + np.arange(200))  # none dropped at 4x
    np.testing.assert_allclose(block.acc[taken], replay.signals.acc[:200], rtol=1e-6, atol=1e-5)  # float32 on the wire
    np.testing.assert_allclose(block.quat[taken], replay.signals.quat[:200], atol=1e-6)


def test_a_replay_speed_the_mtx_cannot_run_at_is_refused_naming_the_recording(walk):
    mapping = load_device_mapping(resource("devices", "neura_sparse.toml"))
    with pytest.raises(MotionFileError, match="cannot be replayed at 5x its 100 Hz"):
        ReplayDevice(walk, mapping=mapping, speed=5)  # 500 Hz: 115200 / 500 is no integer period
    with pytest.raises(MotionFileError, match="speed must be positive"):
        ReplayDevice(walk, mapping=mapping, speed=0)


def test_a_late_poll_feeds_the_whole_pass_and_loses_no_step(shared_data):
    """A poll after the whole pass arrived (the Xsens DOT export, 5.9 s at 60 Hz, played at 4x) gets every step's
    ranking at once, the same as the recording's samples fed straight to the recogniser, and nothing of the
    simulator's next loop."""
    from types import SimpleNamespace

    from app.io.library.library import FeatureCollection
    from app.io.mtx.signals import recording_signals
    from app.state.capture.recognizer import LiveRecognizer
    from app.state.capture.replay import replay_step

    folder = shared_data / "xsens" / "dot"
    if not folder.is_dir():
        pytest.skip(f"the Xsens DOT exports are not in {shared_data}")
    rng = np.random.default_rng(1)
    collection = FeatureCollection("a", [SimpleNamespace(label=c, name=f"{c}.c3d") for c in ("x", "y", "z")],
                                   [rng.normal(size=(90, 15)).cumsum(0) for _ in range(3)], 30.0)
    replay = ReplayDevice(folder, speed=4)
    direct = LiveRecognizer(collection, 30.0, replay.rate, replay.places)
    signals = recording_signals(folder)
    expected = direct.feed(np.arange(signals.n_frames), signals.acc, signals.quat)
    session = dev.connect(dev.CaptureRequest(replay.port, None, None, replay.device_rate))
    try:
        recognizer = LiveRecognizer(collection, 30.0, replay.rate, replay.places)
        first = replay.start_pass(session.buffer)
        while session.buffer.snapshot(last=1).counter[-1] < first + replay.n_frames + 20:
            time.sleep(0.05)
        rankings, done = replay_step(recognizer, session.buffer, first, replay.n_frames)
    finally:
        session.close()
        replay.stop()
    assert done and recognizer.last_counter == first + replay.n_frames - 1
    assert len(rankings) == len(expected) == 11  # 352 samples at 60 Hz: 176 frames at 30 Hz, a step per 15
    assert [[c for c, _ in r.classes] for r in rankings] == [[c for c, _ in r.classes] for r in expected]
