"""The shared time range model: spans in seconds, frames, and notifications only on a change."""

from __future__ import annotations

import pytest

from app.state.time_range import TimeRange


def test_span_notifies_once_per_change_and_orders_its_ends():
    model = TimeRange()
    events = []
    model.subscribe(lambda event, value: events.append((event, value)))
    model.set_span(2.0, 0.5)  # dragged backwards
    model.set_span(0.5, 2.0)  # the same span: no echo
    model.set_shown(True)
    model.set_shown(True)
    model.clear()
    assert events == [("span", (0.5, 2.0)), ("shown", True), ("span", None)]
    assert model.span is None and model.shown


def test_frames_include_the_frame_at_the_end():
    model = TimeRange((0.5, 2.0))
    assert model.frames(120.0) == (60, 241)
    assert TimeRange().frames(120.0) is None


def test_a_non_finite_end_is_refused_with_the_values():
    with pytest.raises(ValueError, match="nan"):
        TimeRange().set_span(0.0, float("nan"))
