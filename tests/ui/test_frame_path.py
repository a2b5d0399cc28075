"""Issue 12, speed: a frame change moves only what changed, the window stays raster, renders are coalesced,
and the off-screen 3D view still shows, exports and turns like the widget it replaced."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent, QWheelEvent
from PySide6.QtOpenGLWidgets import QOpenGLWidget
from PySide6.QtWidgets import QApplication

pytestmark = pytest.mark.gui


def test_a_frame_change_adds_no_actor_and_sets_no_curve_data(qtbot, demo_window, monkeypatch):
    view, plots, session = demo_window.view3d, demo_window.plots, demo_window.session
    renderer = view.plotter.renderer
    props = [renderer.GetViewProps().GetItemAsObject(i) for i in range(renderer.GetViewProps().GetNumberOfItems())]
    created = []
    monkeypatch.setattr(view.plotter, "add_mesh", lambda *a, **k: created.append("mesh"))
    monkeypatch.setattr(view.plotter, "add_actor", lambda *a, **k: created.append("actor"))
    for curve in plots.curves.values():
        monkeypatch.setattr(curve, "setData", lambda *a, **k: created.append("curve data"))
    ranges = {key: plot.viewRange() for key, plot in plots.plots.items()}
    for frame in (120, 480, 900, 1300):
        session.set_frame(frame)
        qtbot.waitUntil(lambda: not view.plotter.interactor.render_pending)  # rendered and painted
        xyz = session.document.body.points[frame]
        seen = np.isfinite(xyz).all(axis=1)
        assert np.allclose(view.scene.markers.points[seen], xyz[seen])
        assert all(abs(c.value() - frame / session.rate) < 1e-9 for c in plots.cursors)
    assert created == []
    assert [renderer.GetViewProps().GetItemAsObject(i) for i in range(len(props))] == props
    assert renderer.GetViewProps().GetNumberOfItems() == len(props)
    assert {key: plot.viewRange() for key, plot in plots.plots.items()} == ranges  # no re-ranging


def test_the_window_has_no_opengl_widget_even_after_the_paired_view_showed(qtbot, demo_window):
    """A QOpenGLWidget anywhere makes Qt composite the whole window through OpenGL on every repaint."""
    assert demo_window.findChildren(QOpenGLWidget) == []
    paired = demo_window.panels["paired"]
    demo_window.show_document(paired)
    qtbot.waitUntil(lambda: paired.plotter is not None)  # its 3D views exist once it has been shown
    demo_window.show_document(demo_window.view3d)
    assert demo_window.findChildren(QOpenGLWidget) == []


def test_frame_changes_between_two_paints_cost_one_render(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    qtbot.waitUntil(lambda: not view.plotter.interactor.render_pending)
    before = view.renders
    for frame in range(200, 260, 6):  # ten frame changes before the event loop runs
        session.set_frame(frame)
    assert view.renders == before  # asked for, not done yet
    qtbot.waitUntil(lambda: view.renders > before)
    qtbot.wait(100)
    assert view.renders == before + 1
    xyz = session.document.body.points[254]
    seen = np.isfinite(xyz).all(axis=1)
    assert np.allclose(view.scene.markers.points[seen], xyz[seen])


def test_a_repaint_of_the_window_copies_the_last_image_and_the_render_comes_in_its_own_event(qtbot, demo_window):
    """A plot pane forces the window's repaint when its scene changes; a render pending then must not run
    inside that repaint (issue 21: the software-GL render and the panes' paints were one long block)."""
    view, session = demo_window.view3d, demo_window.session
    widget = view.plotter.interactor
    qtbot.waitUntil(lambda: not widget.render_pending)
    before = view.renders
    session.set_frame(300)
    assert widget.render_pending
    demo_window.repaint()  # the whole window painted at once, as a plot pane's scene change makes it
    assert view.renders == before and widget.render_pending  # the paint showed the last image
    qtbot.waitUntil(lambda: view.renders == before + 1)  # the pacer's own event rendered the change
    assert not widget.render_pending


def test_the_view_shows_each_frame_and_the_screenshot_is_what_it_shows(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    widget = view.plotter.interactor
    session.set_frame(100)
    qtbot.waitUntil(lambda: not widget.render_pending)
    first = widget.grab().toImage()
    session.set_frame(2000)
    qtbot.waitUntil(lambda: not widget.render_pending)
    second = widget.grab().toImage()
    assert first != second  # the body moved on screen
    shot = view.plotter.screenshot(return_img=True)
    assert shot.shape == (widget.device_size()[1], widget.device_size()[0], 3)
    # the backdrop: the gradient's top colour (#dde6ef) at the top, white at the bottom
    assert np.abs(shot[1, 1].astype(int) - (0xdd, 0xe6, 0xef)).max() <= 3
    assert np.abs(shot[-2, 1].astype(int) - 255).max() <= 3
    shown = second.convertToFormat(second.Format.Format_RGB888)
    row = shot.shape[0] // 2
    line = np.frombuffer(shown.constBits(), np.uint8).reshape(shown.height(), shown.bytesPerLine())
    if shown.width() == shot.shape[1]:  # device pixel ratio 1: the same pixels
        shown_row = line[row, :shot.shape[1] * 3].reshape(-1, 3).astype(int)
        # the same image: Qt's blends onto the screen's format and onto the screenshot's round apart by a few
        difference = np.abs(shown_row - shot[row])
        assert difference.max() <= 8 and difference.mean() < 1.5


def _send_mouse(widget, kind, pos: QPoint, buttons) -> None:
    button = Qt.MouseButton.LeftButton if kind != QMouseEvent.Type.MouseMove else Qt.MouseButton.NoButton
    event = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), button, buttons,
                        Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, event)


def test_a_drag_turns_the_camera_and_the_wheel_zooms(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    session.set_option("follow", False)
    widget = view.plotter.interactor
    start = view.camera_state()
    renders = view.renders
    centre = QPoint(widget.width() // 2, widget.height() // 2)
    left = Qt.MouseButton.LeftButton
    _send_mouse(widget, QMouseEvent.Type.MouseButtonPress, centre, left)
    for dx in range(10, 120, 10):
        _send_mouse(widget, QMouseEvent.Type.MouseMove, centre + QPoint(dx, 0), left)
    _send_mouse(widget, QMouseEvent.Type.MouseButtonRelease, centre + QPoint(110, 0), Qt.MouseButton.NoButton)
    turned = view.camera_state()
    assert not np.allclose(turned["position"], start["position"])
    assert np.allclose(turned["focal_point"], start["focal_point"])  # turned around the focal point
    assert session.selection == ""  # a drag is not a click
    assert view.renders > renders  # the drag rendered as it went
    distance = np.linalg.norm(np.subtract(turned["position"], turned["focal_point"]))
    wheel = QWheelEvent(QPointF(centre), QPointF(widget.mapToGlobal(centre)), QPoint(0, 0), QPoint(0, 120),
                        Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase,
                        False)
    QApplication.sendEvent(widget, wheel)
    zoomed = view.camera_state()
    assert np.linalg.norm(np.subtract(zoomed["position"], zoomed["focal_point"])) < distance


def test_nothing_drawn_is_translucent_with_a_selection_and_its_path(qtbot, demo_window):
    """One translucent actor turns on VTK's order-independent translucency: several passes over the whole view."""
    view, session = demo_window.view3d, demo_window.session
    session.set_option("trajectory", True)
    session.set_selection(session.document.body.labels[3])
    assert view.scene.actors["trajectory"].GetVisibility()
    renderer = view.plotter.renderer
    props = [renderer.GetViewProps().GetItemAsObject(i) for i in range(renderer.GetViewProps().GetNumberOfItems())]
    opacities = [prop.GetProperty().GetOpacity() for prop in props
                 if prop.GetVisibility() and hasattr(prop, "GetProperty") and hasattr(prop.GetProperty(), "GetOpacity")]
    assert opacities and min(opacities) == 1.0
