"""Issue 12, points 2-3: VTK's own keys do nothing, the body stays in view (issue 24, point 1: zoomed too),
a click selects a marker or a bone."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt

from app.ui.view3d.picking import project_to_display

pytestmark = pytest.mark.gui

VTK_KEYS = "swr3eqfpjt"  # surface, wireframe, reset, stereo, exit, exit, fly-to, pick, joystick, trackball


def _render_state(view) -> tuple:
    actors = view.scene.actors
    representations = tuple(actor.GetProperty().GetRepresentation() for name, actor in sorted(actors.items())
                            if hasattr(actor, "GetProperty") and hasattr(actor.GetProperty(), "GetRepresentation"))
    window = view.plotter.render_window
    return representations, bool(window.GetStereoRender()), view.plotter.interactor.isVisible()


def test_vtk_keys_change_no_rendering_state(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    session.set_frame(200)
    session.set_option("trajectory", False)
    before = _render_state(view)
    camera = view.camera_state()
    for key in VTK_KEYS:
        if key in "3ft":  # bound by the window (camera preset, follow, trajectory): those do what the menu says
            continue
        view.plotter.interactor.setFocus()
        qtbot.keyClick(view.plotter.interactor, key)
    assert _render_state(view) == before  # no wireframe, no surface, no stereo, window still there
    assert view.camera_state() == camera  # "r" did not reset (shrink) the view
    assert not view.plotter.render_window.GetStereoRender()
    qtbot.keyClick(view.plotter.interactor, "3")  # the window's "Camera: top", never VTK's stereo
    assert not view.plotter.render_window.GetStereoRender()
    position, focal = np.array(view.plotter.camera.position), np.array(view.plotter.camera.focal_point)
    assert (position - focal)[2] > 0 and np.allclose((position - focal)[:2], 0, atol=1e-6)


def _body_in_view(view, frame: int) -> float:
    """Share of the body's visible points that project inside the view at ``frame``."""
    points = view.session.document.body.points[frame]
    points = points[np.isfinite(points).all(axis=1)]
    xy = project_to_display(view.plotter.renderer, points)
    width, height = view.plotter.renderer.GetSize()
    inside = (xy[:, 0] >= 0) & (xy[:, 0] <= width) & (xy[:, 1] >= 0) & (xy[:, 1] <= height)
    return float(inside.mean())


def test_the_body_stays_in_view_by_default(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    assert session.options["follow"]  # on by default
    for seconds in (0.0, 27.0, 43.8):  # where the performer had walked out of the view
        session.set_time(seconds)
        assert _body_in_view(view, session.frame) == 1.0, seconds


def test_a_click_on_a_bone_selects_its_end(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    session.set_frame(300)
    doc = session.document
    xy = project_to_display(view.plotter.renderer, doc.body.points[session.frame])
    edges = doc.body.edges
    points = xy[edges[:, 0]] + 0.7 * (xy[edges[:, 1]] - xy[edges[:, 0]])  # on each bone, nearer to its end
    clearance = np.nanmin(np.hypot(*(points[:, None] - xy[None]).transpose(2, 0, 1)), axis=1)
    edge = int(np.nanargmax(clearance))  # the bone point farthest from every marker: only the bone is there
    assert clearance[edge] > 14  # farther than a marker click reaches
    a, b = edges[edge]
    point = points[edge]
    ratio = view.plotter.interactor.devicePixelRatioF()
    pos = QPoint(round(point[0] / ratio), round(view.plotter.interactor.height() - point[1] / ratio))
    label = view.marker_at(pos.x(), pos.y())
    assert label in (doc.body.labels[a], doc.body.labels[b])
    with qtbot.waitSignal(session.selectionChanged):
        qtbot.mouseClick(view.plotter.interactor, Qt.MouseButton.LeftButton, pos=pos)
    assert session.selection == label


def test_an_inertial_only_file_is_drawn_as_sensor_frames_without_an_empty_floor(qtbot, window, demo, wait_opened):
    """Issue 12, point 6: an Xsens recording on its own shows its sensors' frames on the reference pose."""
    window.files.open(demo.xsens)
    wait_opened(window)
    view, session = window.view3d, window.session
    assert session.document.is_inertial and session.document.body is None
    layer = view.layers["sensor frames"]
    assert layer.attached and layer.names == session.document.sensor_names
    renderer = view.plotter.renderer
    assert view._static and not any(renderer.HasViewProp(actor) for actor in view._static)  # no floor
    before = np.array(layer.triads.points)
    session.set_frame(session.n_frames // 2)
    assert not np.allclose(before, layer.triads.points)  # the frames turn with the recording
    window.files.open(demo.c3d)
    qtbot.waitUntil(lambda: not session.document.is_inertial and not window.files.loader.busy, timeout=60_000)
    assert "sensor frames" not in view.layers and all(renderer.HasViewProp(actor) for actor in view._static)


def test_playing_the_demo_at_1280x720_keeps_every_marker_in_view(qtbot, demo_window):
    """Issue 24, point 1: the follow camera zooms as well as pans (the hands at 5.6 s, the jumping jack's
    raised arms at 21.2 s left the view), and moves smoothly."""
    view, session = demo_window.view3d, demo_window.session
    demo_window.resize(1280, 720)
    qtbot.waitUntil(lambda: tuple(view.plotter.renderer.GetSize()) == (
        round(view.plotter.interactor.width() * view.plotter.interactor.devicePixelRatioF()),
        round(view.plotter.interactor.height() * view.plotter.interactor.devicePixelRatioF())))
    session.set_frame(0)
    distances, focals, outside = [], [], []
    for frame in range(0, session.n_frames, 2):  # as playback steps through the take
        session.set_frame(frame)
        if _body_in_view(view, frame) < 1.0:
            outside.append(frame / session.document.rate)
        camera = view.plotter.renderer.GetActiveCamera()
        focals.append(camera.GetFocalPoint())
        distances.append(camera.GetDistance())
    assert not outside, f"markers outside the view at {outside[:5]} s"
    distances = np.array(distances)
    assert distances.max() > 1.15 * distances.min()  # it zoomed out and in again, not only panned
    assert np.max(np.abs(np.diff(distances)) / distances[1:]) < 0.05  # no jump between two shown frames
    assert np.max(np.linalg.norm(np.diff(focals, axis=0), axis=1)) < 0.1  # metres per two frames


def test_the_follow_camera_keeps_the_direction_the_user_turned_it_to(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    session.set_frame(100)
    view.camera_preset("side")
    camera = view.plotter.renderer.GetActiveCamera()
    before = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
    session.set_frame(900)
    after = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
    assert np.allclose(before / np.linalg.norm(before), after / np.linalg.norm(after), atol=1e-6)
    assert _body_in_view(view, 900) == 1.0


def _wheel(widget, notches: int) -> None:
    """Turn the mouse wheel over ``widget``'s centre by ``notches`` (forward: positive, zooms in)."""
    from PySide6.QtCore import QPoint, QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication
    centre = QPointF(widget.width() / 2, widget.height() / 2)
    for _ in range(abs(notches)):
        event = QWheelEvent(centre, widget.mapToGlobal(centre), QPoint(0, 0), QPoint(0, 120 if notches > 0 else -120),
                            Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase,
                            False)
        QApplication.sendEvent(widget, event)


def test_a_wheel_zoom_sticks_while_the_camera_follows(qtbot, demo_window):
    """Issue 24, point 1: the next followed frame undid a wheel zoom; now the zoom is kept as a factor on the
    distance that fits the body (followed on, nearer), and a camera preset frames the whole body again."""
    view, session = demo_window.view3d, demo_window.session
    assert session.options["follow"]
    camera = view.plotter.renderer.GetActiveCamera()
    session.set_frame(100)
    view.camera_preset("front")
    session.set_frame(400)
    fitted = camera.GetDistance()  # following, without a zoom of the user's
    session.set_frame(100)
    before = camera.GetDistance()
    _wheel(view.plotter.interactor, 3)
    factor = camera.GetDistance() / before
    assert factor < 0.9  # the wheel zoomed in
    for frame in [*range(101, 400, 3), 400]:  # playing on: the zoom stays
        session.set_frame(frame)
    assert camera.GetDistance() == pytest.approx(fitted * factor, rel=1e-3)
    focal = np.array(camera.GetFocalPoint())
    body = np.nanmean(session.document.body.points[400], axis=0)
    assert np.linalg.norm(focal[:2] - body[:2]) < 0.3  # still following the body (metres)
    _wheel(view.plotter.interactor, -3)  # back out again: the factor returns to 1
    session.set_frame(401)
    session.set_frame(400)
    assert camera.GetDistance() == pytest.approx(fitted, rel=1e-2)
    _wheel(view.plotter.interactor, 2)
    view.camera_preset("front")  # a preset frames the whole body: the zoom is dropped
    session.set_frame(401)
    session.set_frame(400)
    assert camera.GetDistance() == pytest.approx(fitted, rel=1e-3)
    assert _body_in_view(view, 400) == 1.0
