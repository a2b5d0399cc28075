"""The window on the demo data: 3D view, playback keys, selection, cursor sync, overlay offset."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QToolTip

pytestmark = pytest.mark.gui


def test_opens_in_the_background_and_draws_everything(qtbot, window, demo, wait_opened):
    window.files.open(demo.c3d)
    assert window.session.document is None  # the file is read in a worker thread, the window goes on
    window.files.open_measured(demo.xsens)
    wait_opened(window, overlay=True)
    doc = window.session.document
    assert window.windowTitle() == "xmodal — demo.c3d"
    assert doc.body.points.shape == (doc.n_frames, 41, 3)
    scene = window.view3d.scene
    assert scene.markers.n_points == 41 and scene.bones.n_lines == len(doc.body.edges)
    assert scene.triads.n_lines == 15  # five RGB triads
    # plots: virtual and measured curves hold the whole take
    x, y = window.plots.curves[("pitch", "theta_tildeNonevirtual")].getOriginalDataset()
    assert len(x) == doc.n_frames and np.isfinite(y).any()
    xm, ym = window.plots.curves[("pitch", "theta_tildeNonemeasured")].getOriginalDataset()
    assert len(xm) == doc.n_frames and np.isfinite(ym).any()
    # pixels: the body (marker blue) and the triads (pure-ish red) are on screen
    image = window.view3d.plotter.screenshot(return_img=True).astype(int)
    marker_blue = (abs(image[..., 0] - 0x3B) < 30) & (abs(image[..., 1] - 0x82) < 30) & (image[..., 2] > 150)
    triad_red = (image[..., 0] > 200) & (image[..., 1] < 80) & (image[..., 2] < 80)
    assert marker_blue.sum() > 50 and triad_red.sum() > 10


def test_space_plays_and_pauses_arrows_step_home_end_jump(qtbot, demo_window):
    session, clock = demo_window.session, demo_window.clock
    qtbot.keyClick(demo_window, Qt.Key.Key_Space)
    assert clock.playing
    qtbot.waitUntil(lambda: session.frame > 5, timeout=10_000)
    qtbot.keyClick(demo_window, Qt.Key.Key_Space)
    assert not clock.playing
    frame = session.frame
    qtbot.keyClick(demo_window, Qt.Key.Key_Right)
    qtbot.keyClick(demo_window, Qt.Key.Key_Right)
    qtbot.keyClick(demo_window, Qt.Key.Key_Left)
    assert session.frame == frame + 1
    qtbot.keyClick(demo_window, Qt.Key.Key_End)
    assert session.frame == session.n_frames - 1
    qtbot.keyClick(demo_window, Qt.Key.Key_Home)
    assert session.frame == 0
    qtbot.keyClick(demo_window, Qt.Key.Key_Right, Qt.KeyboardModifier.ShiftModifier)
    assert session.frame == round(session.rate)
    assert "frame 121 / 5637" in demo_window.transport.readout.text()


def test_frame_change_moves_the_points_in_place(qtbot, demo_window):
    scene, session = demo_window.view3d.scene, demo_window.session
    actors_before = dict(scene.actors)
    points_object = scene.markers.GetPoints()
    session.set_frame(900)
    assert np.allclose(scene.markers.points, session.document.body.points[900])
    assert scene.actors == actors_before and scene.markers.GetPoints() is points_object


def test_slider_and_speed_and_loop_controls(qtbot, demo_window):
    transport, session = demo_window.transport, demo_window.session
    transport.slider.setValue(500)
    assert session.frame == 500
    transport.speed.setValue(0.5)
    assert session.options["speed"] == 0.5
    transport.loop.setChecked(False)
    assert session.options["loop"] is False
    qtbot.mouseClick(transport.end_button, Qt.MouseButton.LeftButton)
    assert session.frame == session.n_frames - 1


def _isolated_marker(view) -> str:
    """The marker farthest (on screen) from its nearest neighbour, so a click on it is unambiguous."""
    doc = view.session.document
    pos = np.array([[p.x(), p.y()] for p in (view.display_position(m) for m in doc.body.labels)], float)
    dist = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))
    np.fill_diagonal(dist, np.inf)
    return doc.body.labels[int(np.argmax(dist.min(axis=1)))]


def test_click_selects_a_marker_and_shows_its_trajectory(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    session.set_frame(300)
    label = _isolated_marker(view)
    with qtbot.waitSignal(session.selectionChanged):
        qtbot.mouseClick(view.plotter.interactor, Qt.MouseButton.LeftButton, pos=view.display_position(label))
    assert session.selection == label
    assert view.scene.actors["trajectory"].GetVisibility() and view.scene.actors["selected"].GetVisibility()
    assert view.scene.trajectory.n_points == session.n_frames  # the demo has no gaps
    assert demo_window.inspector.selection.text() == label
    assert demo_window.inspector.coordinates.text().startswith("x ")
    qtbot.mouseClick(view.plotter.interactor, Qt.MouseButton.LeftButton, pos=QPoint(3, 3))  # empty corner
    assert session.selection == ""
    assert not view.scene.actors["trajectory"].GetVisibility()


def test_hovering_a_triad_names_the_sensor(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    doc = session.document
    index = doc.sensor_names.index("left_lower_arm")
    from app.ui.view3d.picking import project_to_display
    x, y = project_to_display(view.plotter.renderer, doc.triads[session.frame, index, 3][None])[0]  # z tip
    pos = QPoint(round(x), round(view.plotter.interactor.height() - y))
    assert view.sensor_at(pos.x(), pos.y()) == "left_lower_arm"
    qtbot.mouseMove(view.plotter.interactor, pos)
    qtbot.waitUntil(lambda: QToolTip.text() == "left lower arm")


def test_labels_toggle_from_the_menu_action(qtbot, demo_window):
    labels = demo_window.view3d.scene.actors["labels"]
    assert not labels.GetVisibility()
    demo_window.actions_.labels.trigger()
    assert demo_window.session.options["labels"] and labels.GetVisibility()


def test_cursor_drag_moves_the_3d_view_and_frame_moves_the_cursors(qtbot, demo_window):
    session, plots = demo_window.session, demo_window.plots
    plots.cursors[1].setValue(12.5)  # what dragging the roll plot's cursor does
    assert session.frame == 1500
    assert np.allclose(demo_window.view3d.scene.markers.points, session.document.body.points[1500])
    assert all(c.value() == pytest.approx(12.5) for c in plots.cursors)
    session.set_frame(240)
    assert all(c.value() == pytest.approx(2.0) for c in plots.cursors)


def test_plots_follow_the_sensor_choice_and_share_the_time_axis(qtbot, demo_window):
    plots, session = demo_window.plots, demo_window.session
    plots.sensor_box.setCurrentIndex(session.document.sensor_names.index("right_lower_leg"))
    assert session.sensor == "right_lower_leg"
    _, y = plots.curves[("roll", "phi_tildeNonevirtual")].getOriginalDataset()
    assert np.allclose(y, session.document.signals["right_lower_leg"].phi_tilde, equal_nan=True)
    plots.plots["acc"].setXRange(3.0, 5.0, padding=0)
    lo, hi = plots.plots["pitch"].viewRange()[0]
    assert (lo, hi) == pytest.approx((3.0, 5.0), abs=0.01)  # linked views differ by their axis widths


def test_offset_control_and_estimate(qtbot, demo_window):
    sync, session = demo_window.sync, demo_window.session
    assert sync.offset.isEnabled()
    key = ("acc", "acc0measured")
    _, before = demo_window.plots.curves[key].getOriginalDataset()
    sync.offset.setValue(0.75)
    assert session.offset == pytest.approx(0.75)
    _, after = demo_window.plots.curves[key].getOriginalDataset()
    assert not np.allclose(np.nan_to_num(before), np.nan_to_num(after))
    qtbot.mouseClick(sync.estimate, Qt.MouseButton.LeftButton)
    assert abs(session.offset) < 1.0 / session.rate  # the demo's clocks agree
    assert sync.offset.value() == pytest.approx(session.offset, abs=1e-3)
    qtbot.mouseClick(sync.remove, Qt.MouseButton.LeftButton)
    assert session.overlay is None and not sync.estimate.isEnabled()
    _, gone = demo_window.plots.curves[key].getOriginalDataset()
    assert gone is None or len(gone) == 0


def test_camera_presets_and_follow(qtbot, demo_window):
    view, session = demo_window.view3d, demo_window.session
    view.camera_preset("top")
    position, focal = np.array(view.plotter.camera.position), np.array(view.plotter.camera.focal_point)
    assert (position - focal)[2] > 0 and np.allclose((position - focal)[:2], 0, atol=1e-6)
    session.set_option("follow", True)
    start = view.scene.body_centre(session.frame)
    session.set_time(30.0)  # the performer has walked away from the start by then
    moved = view.scene.body_centre(session.frame) - start
    new_position, new_focal = np.array(view.plotter.camera.position), np.array(view.plotter.camera.focal_point)
    # the camera went with the body (framing its reach around the frame, issue 24: not exactly its centroid)
    assert np.linalg.norm(moved[:2]) > 1.0 and np.linalg.norm(new_focal[:2] - focal[:2] - moved[:2]) < 0.5
    assert np.allclose((new_position - new_focal)[:2], 0, atol=1e-6)  # still looking from the top


def test_the_window_docks_each_panel_once(window):
    from PySide6.QtWidgets import QDockWidget
    titles = sorted(dock.windowTitle() for dock in window.findChildren(QDockWidget))
    assert len(titles) == len(set(titles)), titles
    assert set(window.panels["docks"]) <= set(titles)
    menus = [action.text() for action in window.menuBar().actions()]
    assert len(menus) == len(set(menus)), menus
