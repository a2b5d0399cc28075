"""Issue 24, points 3 and 4: capture in every workspace at 1280x720 and 1600x1000 with the capture panel and
the plots whole; live legends never over the curves; every unit of the device listed; the headers describe
the live stream while it is shown; a finished take comes to the front while the device stays connected."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPointF, QRect, QRectF, Qt
from PySide6.QtWidgets import QGraphicsItem

from app.state.capture.device import DEMO_PORT
from app.state.capture.live_feed import LIVE_WINDOW_S
from app.ui.window.workspaces import WORKSPACES

pytestmark = pytest.mark.gui

SIZES = ((1280, 720), (1600, 1000))
MIN_LIVE_PLOT_HEIGHT_PX = 50  # the capture panel's small plots: a curve, not only axes


def _capture_action(window):
    """Capture ▸ Capture (the panel's entry in the Capture menu)."""
    menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Capture")
    return next(a for a in menu.actions() if a.text() == "Capture")


def _connect(qtbot, window, tmp_path):
    capture = window.panels["capture"]
    capture.form.set_out_root(tmp_path / "takes")
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_device()
    qtbot.waitUntil(lambda: capture.state in ("connected", "idle") and capture.state != "connecting", timeout=30_000)
    assert capture.state == "connected", capture.status_box.message.text()
    qtbot.waitUntil(lambda: window.live_plots.ticks > 5 and capture.plots.curve_points() > 50, timeout=20_000)
    return capture


def _record(qtbot, window, capture, samples: int = 150):
    capture.record()
    qtbot.waitUntil(lambda: capture.preview.last_status is not None and capture.preview.last_status.samples > samples,
                    timeout=20_000)
    capture.stop()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)
    qtbot.waitUntil(lambda: window.session.document is not None and window.session.document.path
                    == capture.last_recording and not window.files.loader.busy, timeout=60_000)


def _in_window(window, widget) -> QRect:
    """The part of ``widget`` the user sees, in window coordinates."""
    seen = widget.visibleRegion().boundingRect()
    return QRect(widget.mapTo(window, seen.topLeft()), seen.size())


def _visible_x_range(window, graphics, plot) -> tuple[float, float, QRectF]:
    """The data x-range of ``plot`` the user sees (its view box clipped by every parent), and that box."""
    box = plot.getViewBox()
    scene = box.mapRectToScene(box.boundingRect())
    viewport = graphics.viewport()
    drawn = graphics.mapFromScene(scene).boundingRect()  # in the viewport's pixels
    shown = _in_window(window, viewport)
    top_left = viewport.mapTo(window, drawn.topLeft())
    drawn_in_window = QRect(top_left, drawn.size())
    seen = drawn_in_window.intersected(shown)
    if seen.isEmpty():
        return np.nan, np.nan, QRectF()
    (x0, x1), _ = box.viewRange()
    left = x0 + (seen.left() - drawn_in_window.left()) / drawn_in_window.width() * (x1 - x0)
    right = x0 + (seen.right() + 1 - drawn_in_window.left()) / drawn_in_window.width() * (x1 - x0)
    return left, right, QRectF(seen)


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("workspace", list(WORKSPACES))
def test_capture_in_every_workspace_shows_the_panel_and_the_plots_whole(qtbot, window, tmp_path, workspace, size):
    """Capture ▸ Capture in the inspect workspace put the panel under the inspector (~200 px, its plots scrolled
    away); in every workspace and size the panel now gets a usable height with its live plots in view, and the
    main plots show the whole take after Stop."""
    window.resize(*size)
    qtbot.waitUntil(lambda: (window.width(), window.height()) == size)
    window.workspaces.switch(workspace)
    dock = window.panels["docks"]["Capture"]
    if dock.isHidden():
        _capture_action(window).trigger()
    qtbot.waitUntil(lambda: dock.isVisible() and not dock.visibleRegion().isEmpty())
    capture = _connect(qtbot, window, tmp_path)
    _record(qtbot, window, capture)
    qtbot.wait(100)  # the layout settles after the take's files are listed
    assert (window.width(), window.height()) == size  # never grown
    assert dock.widget().width() >= dock.width() - 10, (dock.widget().width(), dock.width())  # no empty strip
    panel_height = _in_window(window, capture).height()
    assert panel_height >= 0.75 * window.centralWidget().height(), (panel_height, window.centralWidget().height())
    live = capture.plots
    for plot in (live.acc_plot, live.pitch_plot):
        left, right, seen = _visible_x_range(window, live.graphics, plot)
        assert seen.height() >= MIN_LIVE_PLOT_HEIGHT_PX, seen
        box = plot.getViewBox()
        whole = box.mapRectToScene(box.boundingRect()).height()
        assert seen.height() >= whole - 1, (seen.height(), whole)  # not cut by the scroll area
        assert left <= -LIVE_WINDOW_S + 0.05 and right >= -0.05, (left, right)
    take = window.session.document
    duration = (take.n_frames - 1) / take.rate
    plots = window.plots
    assert not plots.live  # the take is in front
    for key, plot in plots.plots.items():
        left, right, seen = _visible_x_range(window, plots.graphics, plot)
        assert left <= 0.0 and right >= duration, (key, left, right, duration)
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)


def _points_in_scene(plot, curve) -> list[QPointF]:
    x, y = curve.getData()
    if x is None or len(x) == 0:
        return []
    box = plot.getViewBox()
    finite = np.isfinite(x) & np.isfinite(y)
    return [box.mapViewToScene(QPointF(float(a), float(b))) for a, b in zip(x[finite], y[finite])]


def _assert_no_legend_over_a_curve(legends_and_curves) -> int:
    """``(legend, plot, curves)`` triples: no drawn point of a curve lies in its plot's legend rectangle."""
    checked = 0
    for legend, plot, curves in legends_and_curves:
        rect = legend.mapRectToScene(legend.boundingRect())
        assert rect.width() > 0 and legend.items, "the legend is drawn"
        for curve in curves:
            points = _points_in_scene(plot, curve)
            over = [p for p in points if rect.contains(p)]
            assert not over, (legend.items[0][1].text, len(over), rect)
            checked += len(points)
    return checked


def test_live_legends_never_cover_the_curves(qtbot, window, tmp_path):
    """The small live plots drew their legend inside the view box, over the newest second of the curves."""
    window.resize(1280, 720)
    window.workspaces.switch("capture")
    capture = _connect(qtbot, window, tmp_path)
    qtbot.waitUntil(lambda: capture.plots.curve_points() > 300, timeout=20_000)
    live = capture.plots
    checked = _assert_no_legend_over_a_curve([
        (live.acc_legend, live.acc_plot, live.acc_curves),
        (live.pitch_legend, live.pitch_plot, (live.tilde_curve, live.theta_curve))])
    plots = window.plots
    assert plots.live
    checked += _assert_no_legend_over_a_curve(
        [(plots.legends[key], plot, [c for (k, _n), c in plots.curves.items() if k == key])
         for key, plot in plots.plots.items()])
    assert checked > 1000  # the curves were drawn
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_the_device_box_lists_every_unit_without_scrolling(qtbot, window, tmp_path, size):
    window.resize(*size)
    window.workspaces.switch("capture")
    capture = _connect(qtbot, window, tmp_path)
    box = capture.status_box.info_text
    text = box.toPlainText()
    assert "with 5 MTx" in text and len(text.splitlines()) == 6  # the master and its five units
    qtbot.wait(50)
    assert box.verticalScrollBar().maximum() == 0  # nothing scrolled out
    cursor = box.textCursor()
    for line in text.splitlines():  # each unit's line drawn inside the box
        cursor.setPosition(text.index(line) + len(line))
        assert box.viewport().rect().contains(box.cursorRect(cursor)), (line, box.cursorRect(cursor))
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)


def test_while_live_the_headers_describe_the_stream_and_the_overlay_controls_are_off(qtbot, demo_window,
                                                                                      tmp_path):
    window = demo_window
    sync, plots = window.sync, window.plots
    assert sync.source.text().startswith("Measured overlay: ") and sync.estimate.isEnabled()

    def look(plots):
        return {key: (curve.opts["pen"].widthF(), curve.opts["pen"].style(), curve.curve.cacheMode())
                for key, curve in plots.curves.items()}

    file_look = look(plots)
    capture = _connect(qtbot, window, tmp_path)
    assert sync.source.text().startswith(f"Live stream of {capture.session.port_name}"), sync.source.text()
    assert not any(w.isEnabled() for w in (sync.offset, sync.estimate, sync.remove))
    assert plots.sensor_label.text() == "Live sensor:"
    assert all(name.endswith(" live") for key in plots.plots for name in plots.legend_names(key))
    assert plots.plots["acc"].getAxis("bottom").labelText == "time before now (s)"
    live_curve = plots.curves[("pitch", "thetaNonevirtual")]
    # while live the curves are cheap to repaint: 1-px pens, no pixmap cache (issue 21's stalls)
    assert live_curve.opts["pen"].widthF() <= 1.0 and live_curve.curve.cacheMode() == QGraphicsItem.CacheMode.NoCache
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle" and not plots.live, timeout=10_000)
    assert sync.source.text().startswith("Measured overlay: xsens") and sync.estimate.isEnabled()
    assert plots.sensor_label.text() == "Sensor:"
    assert plots.plots["acc"].getAxis("bottom").labelText == "time (s)"
    assert live_curve.opts["pen"].widthF() > 1.0  # the file's look is back: wider pens, cached, dashes kept
    assert live_curve.curve.cacheMode() == QGraphicsItem.CacheMode.DeviceCoordinateCache
    assert plots.curves[("pitch", "thetaNonemeasured")].opts["pen"].style() == Qt.PenStyle.DashLine
    assert look(plots) == file_look


def test_after_stop_the_take_comes_to_the_front_while_connected(qtbot, window, tmp_path):
    """The take opened behind the live stream (plots and 3D view) while the device stayed connected."""
    window.resize(1280, 720)
    window.workspaces.switch("capture")
    capture = _connect(qtbot, window, tmp_path)
    assert window.plots.live and "live" in window.view3d.layers
    _record(qtbot, window, capture)
    assert capture.state == "connected"  # still connected ...
    plots, take = window.plots, window.session.document
    assert not plots.live and "live" not in window.view3d.layers  # ... and the take is what the window shows
    assert window.documents.currentWidget() is window.view3d
    x, _ = plots.curves[("pitch", "thetaNonevirtual")].getData()
    assert len(x) == take.n_frames and x.min() >= 0.0  # the take's curves, not the last seconds of the stream
    header = window.sync.source.text()
    assert header.startswith("Measured overlay: ") and "the device streams on in the capture panel" in header
    updates = capture.plots.updates
    qtbot.waitUntil(lambda: capture.plots.updates >= updates + 5, timeout=5_000)  # the panel keeps the stream
    capture.record()  # recording again brings the stream to the front
    qtbot.waitUntil(lambda: capture.state == "recording" and plots.live and "live" in window.view3d.layers,
                    timeout=20_000)
    capture.stop()  # and the next take comes to the front again
    qtbot.waitUntil(lambda: capture.state == "connected" and not plots.live, timeout=30_000)
    qtbot.waitUntil(lambda: not window.files.loader.busy, timeout=60_000)
    window.capture_state.show_live()  # Capture ▸ Show the live stream
    qtbot.waitUntil(lambda: plots.live and "live" in window.view3d.layers, timeout=5_000)
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle" and not plots.live, timeout=10_000)
