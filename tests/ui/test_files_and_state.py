"""Opening files (dialog paths, drops, recent files), failures as dialogs, gaps, session
files, exports, persistence, and the --smoke-test entry point."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent

from app.io.c3d.file import write_c3d
from app.io.loader import load_motion
from app.ui.settings import recent_files

pytestmark = pytest.mark.gui


def _wait_error(qtbot, window):
    qtbot.waitUntil(lambda: bool(window.errors) and not window.files.loader.busy, timeout=30_000)
    assert window.error_box is not None and window.error_box.isVisible()
    return window.errors[-1]


def test_broken_file_gives_a_dialog_naming_it(qtbot, window, tmp_path):
    broken = tmp_path / "broken.c3d"
    broken.write_bytes(b"\x02\x50this is not a c3d file" * 10)
    window.open_path(broken)
    message = _wait_error(qtbot, window)
    assert "broken.c3d" in message and "Traceback" not in message
    assert window.error_box.text() == message
    assert window.session.document is None


def test_missing_and_unsupported_files_give_dialogs(qtbot, window, tmp_path):
    window.open_path(tmp_path / "nowhere.c3d")
    assert "nowhere.c3d: no such file" in _wait_error(qtbot, window)
    text = tmp_path / "notes.txt"
    text.write_text("hello\nworld\n")
    window.open_path(text)
    assert "notes.txt" in _wait_error(qtbot, window)


def test_xsens_beside_nothing_is_explained(qtbot, window, demo):
    window.files.open_measured(demo.xsens)
    assert "open a C3D or AMC file first" in _wait_error(qtbot, window)


def test_a_broken_file_keeps_what_was_open(qtbot, demo_window, tmp_path):
    shown = demo_window.session.document
    bad = tmp_path / "bad.amc"
    bad.write_text(":FULLY-SPECIFIED\n1\nroot 1 2\n")
    demo_window.open_path(bad)
    assert "bad.amc" in _wait_error(qtbot, demo_window)
    assert demo_window.session.document is shown and demo_window.session.overlay is not None


def test_drop_opens_files_and_remembers_them(qtbot, window, demo, wait_opened):
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(demo.c3d))])
    event = QDropEvent(QPointF(200, 200), Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                       Qt.KeyboardModifier.NoModifier)
    window.dragEnterEvent(event)  # Qt delivers drop events only inside a real drag; call the handlers
    assert event.isAccepted()
    window.dropEvent(event)
    wait_opened(window)
    assert window.session.document.path == demo.c3d
    assert recent_files(window.settings)[0] == str(demo.c3d.resolve())
    assert [a.text() for a in window.actions_.recent_menu.actions()] == ["demo.c3d"]


def test_recent_file_menu_reopens(qtbot, make_window, demo, wait_opened):
    first = make_window()
    first.files.open(demo.c3d)
    wait_opened(first)
    first.close()
    second = make_window()
    actions = second.actions_.recent_menu.actions()
    assert [a.text() for a in actions] == ["demo.c3d"]
    actions[0].trigger()
    wait_opened(second)
    assert second.session.document.path.name == "demo.c3d"


def test_xsens_opened_from_the_open_dialog_beside_mocap_becomes_the_overlay(qtbot, window, demo, wait_opened):
    window.open_path(demo.c3d)
    wait_opened(window)
    window.open_path(demo.xsens)
    wait_opened(window, overlay=True)
    assert window.session.document.path == demo.c3d and window.session.overlay is not None


def test_xsens_alone_plots_its_signals_without_a_body(qtbot, window, demo, wait_opened):
    window.open_path(demo.xsens)
    wait_opened(window)
    doc = window.session.document
    assert doc.is_inertial and doc.body is None and doc.rate == 100.0
    _, y = window.plots.curves[("pitch", "thetaNonevirtual")].getOriginalDataset()
    assert np.isfinite(y).all()  # real MTx orientations give θ directly
    window.session.set_frame(50)  # no body: the 3D view must cope
    assert window.inspector.missing.text() == "—"


def test_the_floor_is_refitted_in_place_for_the_next_file(qtbot, window, demo, wait_opened):
    window.open_path(demo.xsens)  # no body: the default 4 m floor around the origin
    wait_opened(window)
    view = window.view3d
    actors = list(view._static)
    assert view._floor_mesh.bounds[:2] == (-2.0, 2.0)
    window.open_path(demo.c3d)
    qtbot.waitUntil(lambda: window.session.document is not None and window.session.document.body is not None,
                    timeout=60_000)
    assert view._static == actors  # the same floor and axes actors, not new ones
    assert view._floor_mesh.bounds[:2] != (-2.0, 2.0)  # refitted under the performer


def test_gaps_hide_markers_and_are_shaded(qtbot, window, demo, tmp_path, wait_opened):
    motion = load_motion(demo.c3d)
    positions = np.array(motion.positions)
    lwra = motion.index("LWRA")
    positions[100:220, lwra] = np.nan
    path = tmp_path / "gappy.c3d"
    write_c3d(replace(motion, positions=positions), path)
    window.open_path(path)
    wait_opened(window)
    window.session.set_sensor("left_lower_arm")  # LWRA defines this sensor: it has the gap too
    assert window.plots.gap_spans == 1
    window.session.set_frame(150)
    scene = window.view3d.scene
    assert not scene.visible[lwra] and scene.visible.sum() == 40
    assert scene.markers.n_verts == 40
    assert "LWRA" in window.inspector.missing.text()
    assert not scene.triad_visible[window.session.document.sensor_names.index("left_lower_arm")]
    window.session.set_selection("LWRA")
    assert scene.trajectory.n_lines == 2  # broken at the gap
    assert not scene.actors["selected"].GetVisibility()
    assert window.inspector.coordinates.text() == "missing (gap)"
    window.session.set_frame(300)
    assert scene.visible.all() and scene.actors["selected"].GetVisibility()


@pytest.mark.data
def test_amc_draws_the_bone_hierarchy(qtbot, window, shared_data, wait_opened):
    window.open_path(shared_data / "hdm05" / "amc" / "HDM_dg_06-03_03_120.amc")
    wait_opened(window)
    doc = window.session.document
    assert doc.kind == "skeleton motion"
    assert window.view3d.scene.bones.n_lines == len(doc.motion.skeleton.edges) > 20
    assert doc.triads is not None


def test_session_file_round_trip(qtbot, make_window, demo, tmp_path, wait_opened):
    first = make_window()
    first.files.open(demo.c3d)
    first.files.open_measured(demo.xsens)
    wait_opened(first, overlay=True)
    first.session.set_offset(0.25)
    first.session.set_sensor("right_lower_arm")
    first.session.set_frame(777)
    first.session.set_selection("RFIN")
    first.session.set_option("labels", True)
    first.view3d.camera_preset("side")
    camera = first.view3d.camera_state()
    path = tmp_path / "take.xmodal.json"
    first.actions_.save_session(str(path))
    state = json.loads(path.read_text())
    assert state["frame"] == 777 and state["offset_s"] == 0.25 and state["measured"].endswith("xsens")

    second = make_window()
    second.open_path(path)
    qtbot.waitUntil(lambda: second.session.selection == "RFIN" and not second.files.loader.busy, timeout=60_000)
    s = second.session
    assert (s.frame, s.sensor, s.offset, s.options["labels"]) == (777, "right_lower_arm", 0.25, True)
    qtbot.waitUntil(lambda: np.allclose(second.view3d.camera_state()["position"], camera["position"]))


def test_bad_session_file_is_a_dialog(qtbot, window, tmp_path):
    path = tmp_path / "broken.xmodal.json"
    path.write_text("{not json")
    window.open_path(path)
    assert "broken.xmodal.json: not a session file" in window.errors[-1]
    path.write_text(json.dumps({"format": "something-else"}))
    window.open_path(path)
    assert "not an xmodal session file" in window.errors[-1]


def test_exports_write_png_and_visible_csv(qtbot, demo_window, tmp_path, file_writes):
    from app.ui.window import exports
    actions = demo_window.actions_
    actions.export_to(tmp_path / "view.png", exports.export_view_png, "view3d")
    actions.export_to(tmp_path / "plots.png", exports.export_plots_png, "plots")
    demo_window.plots.plots["pitch"].setXRange(2.0, 4.0, padding=0)
    file_writes.start()
    actions.export_to(tmp_path / "plots.csv", exports.export_plots_csv, "plots")
    qtbot.waitUntil(lambda: not actions.export_tasks.busy, timeout=30_000)  # written in a worker
    file_writes.stop()
    assert str(tmp_path / "plots.csv") in file_writes.paths()  # renamed into place (atomic) ...
    assert file_writes.on_main_thread() == []  # ... and written, off the GUI thread
    assert not list(tmp_path.glob(".plots.csv.*"))  # no temporary left
    assert not demo_window.errors
    for name in ("view.png", "plots.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "plots.csv") as handle:
        assert handle.readline().startswith("# sensor: ")
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    assert header[0] == "time_s" and "pitch_theta_tildevirtual" in header and "acc_acc2measured" in header
    times = np.array([float(r[0]) for r in body])
    assert times.min() >= 1.99 and times.max() <= 4.01 and len(times) > 200


def test_export_to_an_unwritable_place_is_a_dialog(qtbot, demo_window, tmp_path):
    from app.ui.window import exports
    demo_window.actions_.export_to(tmp_path / "no" / "such" / "dir" / "plots.csv", exports.export_plots_csv,
                                   "plots")
    qtbot.waitUntil(lambda: bool(demo_window.errors), timeout=30_000)  # the worker's failure, on the GUI thread
    assert "plots.csv: could not export" in demo_window.errors[-1]


def test_view_options_and_layout_persist(qtbot, make_window):
    first = make_window()
    first.session.set_option("labels", True)
    first.session.set_option("speed", 2.0)
    first.resize(1111, 777)
    first.close()
    second = make_window()
    assert second.session.options["labels"] and second.session.options["speed"] == 2.0
    assert second.actions_.labels.isChecked() and second.transport.speed.value() == 2.0
    assert second.settings.value("workspace/inspect/state") is not None  # the workspace's dock arrangement


def test_smoke_test_entry_point(tmp_path, demo):
    # no frame-rate gate here: this machine's load is no property of the code (the gate is tested below)
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "config"), XMODAL_SMOKE_MIN_SHARE="0")
    out = subprocess.run([sys.executable, "-m", "app", "--smoke-test", str(demo.c3d)], capture_output=True,
                         text=True, env=env, timeout=240)
    assert out.returncode == 0, out.stderr
    assert "xmodal smoke test: ok: opened demo.c3d" in out.stdout


def test_smoke_test_fails_when_it_shows_too_few_frames(tmp_path, demo):
    """Issue 24, point 8: a share of the expected frames no window reaches fails the smoke test, saying so."""
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "config"), XMODAL_SMOKE_MIN_SHARE="1000")
    out = subprocess.run([sys.executable, "-m", "app", "--smoke-test", str(demo.c3d)], capture_output=True,
                         text=True, env=env, timeout=240)
    assert out.returncode == 1 and "FAILED" in out.stderr and "it should show" in out.stderr, out.stderr


def test_smoke_test_fails_on_a_broken_file(tmp_path):
    broken = tmp_path / "broken.c3d"
    broken.write_bytes(b"garbage" * 50)
    env = dict(os.environ, XDG_CONFIG_HOME=str(tmp_path / "config"))
    out = subprocess.run([sys.executable, "-m", "app", "--smoke-test", str(broken)], capture_output=True,
                         text=True, env=env, timeout=240)
    assert out.returncode != 0 and "broken.c3d" in out.stderr and "Traceback" not in out.stderr


def test_the_smoke_test_expects_the_screen_pace_not_every_frame_of_a_fast_take():
    """Issue 24, point 8: the smoke test fails below half of what it should show; a 120 Hz take shows
    every other frame at the clock's 60 Hz by design (not dropped frames)."""
    from app.ui.launch import SMOKE_PLAY_S, expected_frames
    from app.ui.playback.clock import MAX_TICK_HZ
    assert expected_frames(120.0) == SMOKE_PLAY_S * MAX_TICK_HZ
    assert expected_frames(30.0) == SMOKE_PLAY_S * 30.0
