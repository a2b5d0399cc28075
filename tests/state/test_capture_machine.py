"""The capture state machine (app.state.capture.machine) and the one live sampler of CaptureState."""

from types import SimpleNamespace

import numpy as np
import pytest

from app.io.mtx.samples import SampleBlock
from app.state.capture.machine import INTENTS, STATES, TRANSITIONS, allows, check_transition, controls
from app.state.capture.model import CaptureState

# the panel's paths through the machine: connect/disconnect, a take, a failed start, a port lost while recording
PATHS = {
    "connect, disconnect": ["connecting", "connected", "disconnecting", "idle"],
    "a failed connect": ["connecting", "idle"],
    "a take": ["connecting", "connected", "starting", "recording", "stopping", "connected"],
    "a failed start": ["connecting", "connected", "starting", "connected"],
    "lost while starting": ["connecting", "connected", "starting", "disconnecting", "idle"],
    "lost while recording": ["connecting", "connected", "starting", "recording", "stopping", "disconnecting",
                             "idle"],
}


@pytest.mark.parametrize("path", PATHS.values(), ids=PATHS.keys())
def test_the_panels_paths_are_allowed_and_notified_in_order(path):
    model, seen = CaptureState(), []
    model.subscribe(lambda event, value: seen.append(value) if event == "state" else None)
    for state in path:
        model.set_state(state)
    assert seen == path


@pytest.mark.parametrize("old,new", [("idle", "recording"), ("idle", "connected"), ("connected", "recording"),
                                     ("recording", "connected"), ("recording", "idle"), ("disconnecting",
                                                                                         "connected")])
def test_a_transition_the_machine_forbids_is_refused_and_changes_nothing(old, new):
    model = CaptureState()
    model.state = old
    with pytest.raises(ValueError, match=f"from '{old}' to '{new}'"):
        model.set_state(new)
    assert model.state == old
    with pytest.raises(ValueError, match="unknown capture state"):
        check_transition(old, "paused")


def _reachable(start):
    seen, todo = {start}, [start]
    while todo:
        for nxt in TRANSITIONS[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    return seen


def test_every_state_is_reachable_from_idle_and_leads_back_to_it():
    assert _reachable("idle") == set(STATES)
    assert all("idle" in _reachable(state) for state in STATES)


def test_the_controls_follow_the_intents_of_each_state():
    assert {i for i in INTENTS if allows("idle", i)} == {"connect", "edit_settings"}
    assert {i for i in INTENTS if allows("connected", i)} == {"disconnect", "record", "edit_places"}
    assert {i for i in INTENTS if allows("recording", i)} == {"stop"}
    for state in ("connecting", "starting", "stopping", "disconnecting"):  # busy: nothing to press
        shown = controls(state)
        assert not (shown.connect_enabled or shown.record_enabled or shown.stop_enabled or shown.places_enabled)
    idle, connected, recording = controls("idle"), controls("connected"), controls("recording")
    assert idle.connect_text == "Connect" and idle.connect_enabled and idle.settings_editable
    assert connected.connect_text == "Disconnect" and connected.record_enabled and not connected.settings_visible
    assert recording.stop_enabled and not recording.places_enabled and not recording.connect_enabled


class CountingBuffer:
    """A session buffer that counts how often it is read."""

    def __init__(self, block):
        self.block, self.reads = block, 0

    def snapshot(self, last=None):
        self.reads += 1
        return self.block


def _block(n=50, d=2):
    rng = np.random.default_rng(0)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, d, 1))
    acc = rng.normal(size=(n, d, 3)) + [0.0, 0.0, 9.81]
    return SampleBlock(counter=np.arange(n, dtype=np.int64), received=np.arange(n) / 100.0, acc=acc,
                       gyr=np.zeros((n, d, 3)), mag=np.zeros((n, d, 3)), quat=quat)


def test_one_sample_per_tick_is_published_to_every_listener():
    buffer = CountingBuffer(_block())
    connection = SimpleNamespace(buffer=buffer, configuration=SimpleNamespace(sample_rate_hz=100.0))
    model = CaptureState()
    assert model.sample_live() is None  # nothing connected: nothing published
    model.set_connection(connection, ("hip", "head"))
    got = {"plots": [], "window": []}
    for name in got:
        model.subscribe(lambda event, value, name=name: got[name].append(value) if event == "live" else None)
    snapshot = model.sample_live()
    assert buffer.reads == 1 and got["plots"] == got["window"] == [snapshot] and model.live is snapshot
    assert snapshot.signals.acc.shape == (50, 2, 3) and snapshot.signals.times[-1] == 0.0
    np.testing.assert_array_equal(snapshot.orientation, [[1.0, 0.0, 0.0, 0.0]] * 2)
    model.set_connection(None)
    assert model.live is None and model.sample_live() is None and buffer.reads == 1


def test_the_stream_is_in_front_from_connect_a_finished_take_until_the_next_record_or_show_live():
    """Issue 24, point 3: after Stop the take must come to the front, not stay behind the live stream."""
    from app.state.capture.model import TakeFinished
    model = CaptureState()
    seen = []
    model.subscribe(lambda event, value: seen.append(value) if event == "live_front" else None)
    assert not model.live_front
    model.set_connection(object(), ("hip",))
    model.set_take("take-001")
    model.finish_take(TakeFinished("take-001"))
    assert not model.live_front  # the take in front, still connected
    model.set_take("take-002")  # Record again
    model.finish_take(TakeFinished("take-002"))
    model.show_live()  # Capture ▸ Show the live stream
    assert model.live_front
    model.set_connection(None)
    model.show_live()  # nothing to show once disconnected
    assert not model.live_front
    assert seen == [True, False, True, False, True, False]  # notified only on changes
