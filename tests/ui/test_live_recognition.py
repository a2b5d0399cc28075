"""Live recognition in the capture panel: the demo device performs one class, then another, and the live
ranking's top class follows within the issue's second (issue 15)."""

from __future__ import annotations

import time

import pytest

from app.io.mtx.signals import class_signals
from app.state.capture.device import DEMO_PORT
from app.state.capture.recognition import NO_LIBRARY

pytestmark = pytest.mark.gui
CLASSES = ("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick")  # those of class_clip_library


@pytest.fixture(scope="module")
def class_library(class_clip_library):
    return class_clip_library


def _wait_for_top(qtbot, state, motion_class: str, after_counter: int, timeout: int):
    """The first published ranking at or after ``after_counter`` whose top class is ``motion_class``."""
    found = []

    def check():
        found[:] = [r for r in list(state.history) if r.counter >= after_counter and r.top == motion_class][:1]
        return bool(found)

    qtbot.waitUntil(check, timeout=timeout)
    return found[0]


def test_the_top_class_follows_the_performed_class_within_a_second(qtbot, window, class_library):
    capture, retrieval = window.panels["capture"], window.panels["retrieval"]
    view = capture.live_tabs.ranking_view
    assert view.status.text() == NO_LIBRARY and view.classes.rowCount() == 0  # says what to do
    with qtbot.waitSignal(retrieval.libraryChanged, timeout=120_000):
        retrieval.open_library(class_library)
    capture.live_tabs.setCurrentWidget(view)
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_button.click()
    qtbot.waitUntil(lambda: capture.state == "connected", timeout=30_000)
    qtbot.waitUntil(lambda: capture.live_tabs.recognition.recognizer is not None, timeout=120_000)
    rate = capture.session.configuration.sample_rate_hz
    device = capture.demo.device
    state = capture.live_tabs.state
    capture.demo.perform("squat")
    qtbot.waitUntil(lambda: device.switched_at is not None, timeout=10_000)
    first = device.switched_at
    # squat is recognised (after the window has filled with it) ...
    _wait_for_top(qtbot, state, "squat", first + int(3 * rate), timeout=30_000)
    assert view.top_class is not None and view.excerpts.rowCount() > 0
    # ... then the performer switches to circling the arms (signals made first: the switch itself is instant)
    circles = class_signals("rotate_arms", rate, 5)
    device.perform(circles)
    qtbot.waitUntil(lambda: device.switched_at != first, timeout=10_000)
    switched = device.switched_at
    ranking = _wait_for_top(qtbot, state, "rotate_arms", switched, timeout=30_000)
    seen = time.monotonic()
    latency_stream_s = (ranking.counter - switched) / rate  # performed time until a ranking shows it on top
    block = capture.session.buffer.snapshot()
    arrived = block.received[block.counter == switched]
    latency_wall_s = seen - float(arrived[0]) if len(arrived) else float("nan")  # includes the test's polling
    print(f"\nswitch -> top class: {latency_stream_s:.2f} s of stream; seen by the test {latency_wall_s:.2f} s "
          f"after the first sample of the new movement arrived; {capture.live_tabs.recognition.steps} steps published")
    assert latency_stream_s <= 1.0, f"the top class changed {latency_stream_s:.2f} s after the switch"
    qtbot.waitUntil(lambda: view.top_class == state.ranking.top, timeout=5_000)  # the view shows the newest
    # what the step names (a class under its threshold, or nothing known) above the classes, thresholds beside
    assert state.rejection is not None and state.ranking.decision is not None
    qtbot.waitUntil(lambda: view.decision.text() == f"Now: {state.ranking.decision.text()}", timeout=5_000)
    assert view.classes.item(0, 2).text() == f"{state.rejection.thresholds[view.top_class]:.3g}"
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=30_000)
    qtbot.waitUntil(lambda: "Connect a device" in view.status.text(), timeout=5_000)
