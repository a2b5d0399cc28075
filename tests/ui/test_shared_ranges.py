"""The time ranges panels share are models: the plots draw and write them, the others read only the models."""

from __future__ import annotations

import pytest

from app.state.calibration import FIT_WINDOW
from app.ui.calibration.panel import MODES

pytestmark = pytest.mark.gui


def test_the_plots_keep_the_view_range_model_and_the_calibration_fits_on_it(qtbot, demo_window):
    window = demo_window
    window.plots.plots["acc"].setXRange(3.0, 5.0, padding=0)  # the user zooms one plot (the axes are linked)
    assert window.plots_range.span == pytest.approx((3.0, 5.0), abs=0.01)
    panel = window.panels["calibration"]
    panel.fit_to_plots()
    assert (panel.fit_start.value(), panel.fit_end.value()) == pytest.approx((3.0, 5.0), abs=0.01)
    assert MODES[panel.mode_box.currentIndex()][0] == FIT_WINDOW


def test_the_query_range_is_drawn_from_its_model_and_a_drag_writes_it_back(qtbot, demo_window):
    window = demo_window
    overlay, model = window.plots.query_overlay, window.query_range
    assert not overlay.visible  # nothing asked for a range yet
    retrieval = window.panels["retrieval"]
    retrieval.set_range(1.0, 2.0)
    assert model.shown and overlay.visible and overlay.region.getRegion() == pytest.approx((1.0, 2.0))
    overlay.region.setRegion((1.5, 2.5))  # what a drag does
    assert model.span == pytest.approx((1.5, 2.5))
    rate = window.session.rate
    assert model.frames(rate) == (round(1.5 * rate), round(2.5 * rate) + 1)  # what the query is cut to
    retrieval.set_source("current")
    assert not model.shown and not overlay.visible and model.span == pytest.approx((1.5, 2.5))


def test_the_session_notifies_its_events_and_its_qt_signals_adapt_them(qtbot, demo_window):
    session = demo_window.session
    events = []
    session.subscribe(lambda event, value: events.append((event, value)))
    with qtbot.waitSignal(session.frameChanged) as frame_signal:
        session.set_frame(5)
    session.set_frame(5)  # no change: no event
    with qtbot.waitSignal(session.optionChanged) as option_signal:
        session.set_option("labels", not session.options["labels"])
    assert frame_signal.args == [5] and option_signal.args == ["labels", session.options["labels"]]
    assert events == [("frame", 5), ("option", ("labels", session.options["labels"]))]
