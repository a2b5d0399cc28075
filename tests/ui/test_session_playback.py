"""Session state rules and the playback clock (a fake clock makes time exact)."""

from __future__ import annotations

import numpy as np
import pytest

from app.io.loader import load_motion
from app.state.document import load_document
from app.ui.playback.clock import PlaybackClock
from app.ui.session import Session

pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def demo_doc(demo):
    return load_document(demo.c3d)


@pytest.fixture(scope="module")
def demo_xsens(demo):
    return load_motion(demo.xsens)


@pytest.fixture
def session(qtbot, demo_doc):
    s = Session()
    s.set_document(demo_doc)
    return s


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_frame_is_clamped_and_emitted_only_on_change(qtbot, session):
    seen = []
    session.frameChanged.connect(seen.append)
    session.set_frame(10)
    session.set_frame(10)
    session.set_frame(-5)
    session.set_frame(10**9)
    assert seen == [10, 0, session.n_frames - 1]
    session.set_time(1.0)
    assert session.frame == round(session.rate)


def test_options_are_checked_and_speed_is_clamped(qtbot, session):
    seen = []
    session.optionChanged.connect(lambda name, value: seen.append((name, value)))
    session.set_option("speed", 10)
    session.set_option("speed", 4.0)
    session.set_option("labels", True)
    assert seen == [("speed", 4.0), ("labels", True)]
    with pytest.raises(KeyError):
        session.set_option("colour", 1)


def test_selection_accepts_only_known_labels(qtbot, session):
    with qtbot.waitSignal(session.selectionChanged) as blocker:
        session.set_selection("LWRA")
    assert blocker.args == ["LWRA"]
    session.set_selection("NOT_A_MARKER")
    assert session.selection == ""


def test_overlay_offset_is_estimated_and_shifts_the_measured_signals(qtbot, session, demo_xsens):
    late = demo_xsens[50:]  # starts 0.5 s into the take: its time 0 is mocap time 0.5 s
    session.set_measured(late)
    assert session.offset == pytest.approx(0.5, abs=1.0 / session.rate)
    at_estimate = session.overlay.signals["hip"].acc.copy()
    with qtbot.waitSignal(session.measuredChanged):
        session.set_offset(1.5)
    assert session.offset == 1.5
    moved = session.overlay.signals["hip"].acc
    assert not np.allclose(np.nan_to_num(moved), np.nan_to_num(at_estimate))
    # the first second of the mocap take now lies before the real recording: a gap, not zeros
    assert np.isnan(moved[: int(session.rate)]).all()
    assert session.estimate_offset() == pytest.approx(0.5, abs=1.0 / session.rate)


def test_overlay_needs_a_mocap_document(qtbot, demo_xsens):
    with pytest.raises(ValueError, match="mocap"):
        Session().set_measured(demo_xsens)


def test_playback_keeps_to_the_clock_and_drops_frames(qtbot, session):
    fake = FakeClock()
    clock = PlaybackClock(session, clock=fake)
    with qtbot.waitSignal(clock.playingChanged):
        clock.play()
    fake.now += 0.5  # half a second passes in one go, as if a render took that long
    qtbot.waitUntil(lambda: session.frame == 60)
    assert clock.dropped == 59 and clock.ticks == 1
    session.set_option("speed", 2.0)
    fake.now += 0.5
    qtbot.waitUntil(lambda: session.frame == 60 + 120)
    session.set_frame(1000)  # a seek re-anchors the clock there
    fake.now += 0.25
    qtbot.waitUntil(lambda: session.frame == 1000 + 60)
    clock.pause()
    assert not clock.playing


def test_playback_loops_or_stops_at_the_end(qtbot, session):
    fake = FakeClock()
    clock = PlaybackClock(session, clock=fake)
    n = session.n_frames
    session.set_frame(n - 10)
    clock.play()
    fake.now += 20 / session.rate
    qtbot.waitUntil(lambda: session.frame == 10)  # wrapped: n - 10 + 20 frames
    session.set_option("loop", False)
    session.set_frame(n - 5)
    with qtbot.waitSignal(clock.playingChanged, check_params_cb=lambda playing: not playing):
        fake.now += 1.0
    assert session.frame == n - 1
    clock.play()  # at the end and not looping: starts over
    assert session.frame == 0 and clock.playing
    clock.pause()


def test_playback_with_the_real_clock_advances(qtbot, session):
    clock = PlaybackClock(session)
    clock.play()
    qtbot.waitUntil(lambda: session.frame >= 12, timeout=10_000)
    clock.pause()
    assert clock.ticks >= 1


def test_plot_legends_list_the_measured_curves_only_with_an_overlay(qtbot, session, demo_xsens):
    from app.ui.plots.panel import PlotsPanel
    plots = PlotsPanel(session)
    qtbot.addWidget(plots)
    plots._on_session_motion()  # the panel came after the document: catch up as on motionChanged
    assert plots.legend_names("pitch") == ["θ̃ (â) virtual", "θ (ĝ) virtual"]
    assert plots.legend_names("acc") == ["a_x virtual", "a_y virtual", "a_z virtual"]
    with qtbot.waitSignal(session.measuredChanged):
        session.set_measured(demo_xsens)
    assert plots.legend_names("pitch") == ["θ̃ (â) virtual", "θ (ĝ) virtual", "θ̃ (â) measured", "θ (ĝ) measured"]
    assert plots.legend_names("roll")[2:] == ["φ̃ (â) measured", "φ (ĝ) measured"]
    assert len(plots.legend_names("acc")) == 6
    session.set_measured(None)
    assert plots.legend_names("roll") == ["φ̃ (â) virtual", "φ (ĝ) virtual"]


def test_plots_name_a_real_recording_measured_use_seconds_and_say_what_to_do_when_empty(qtbot, demo_xsens):
    """Issue 12, point 6: measured/virtual named right, one time unit, legends off the data, an empty state."""
    from app.state.document import document_from_motion
    from app.ui.plots.panel import PlotsPanel
    from app.ui.session import Session
    session = Session()
    plots = PlotsPanel(session)
    qtbot.addWidget(plots)
    assert plots.stack.currentWidget() is plots.empty and "Open a C3D" in plots.empty.text()
    session.set_document(document_from_motion("take", demo_xsens))  # an Xsens recording on its own
    assert plots.stack.currentWidget() is plots.graphics
    assert plots.legend_names("pitch") == ["θ̃ (â) measured", "θ (ĝ) measured"]
    for key, plot in plots.plots.items():
        assert plot.legend is None  # no legend inside the data area
        assert not plot.getAxis("bottom").autoSIPrefix  # never "ms" on one plot and "s" on another
        assert plots.legends[key].scene() is plot.scene()
    assert plots.plots["acc"].getAxis("bottom").labelText == "time (s)"
    session.set_document(None)
    assert plots.stack.currentWidget() is plots.empty
