"""The capture panel on the demo device: connect -> live preview, record, stop -> the take opens and the
preview goes on; a vanished port; the body places (dialog, mapping files, remembered, used by the recording)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QDialogButtonBox

from app.core.placements import PAPER_SENSORS
from app.io.mtx.replay import replay_log
from app.io.xsens.trial import load_device_mapping, read_xsens_trial
from app.state.capture.device import DEMO_PORT, PLACES_FILE
from app.state.capture.machine import controls
from app.state.device_places import load_places
from app.ui.window.panels import install_panels

pytestmark = pytest.mark.gui


@pytest.fixture
def capture(window, tmp_path):
    panels = getattr(window, "panels", None) or install_panels(window, window.session)  # the window has them
    panel = panels["capture"]
    panel.form.set_out_root(tmp_path / "takes")
    return panel


def _samples(panel) -> int:
    """Samples of the take being recorded (0 before the first tick of a recording)."""
    status = panel.preview.last_status
    return status.samples if status is not None else 0


def _connect(qtbot, panel, kind: str = "auto"):
    panel.form.port_box.setCurrentText(DEMO_PORT)
    panel.form.kind_box.setCurrentText(kind)
    panel.connect_button.click()
    qtbot.waitUntil(lambda: panel.state in ("connected", "idle") and panel.state != "connecting", timeout=30_000)
    assert panel.state == "connected", panel.status_box.message.text()


def test_demo_device_connects_and_shows_ids_codes_and_firmware(qtbot, capture):
    assert capture.form.port_box.itemText(0) == DEMO_PORT  # always offered, hardware or not
    _connect(qtbot, capture)
    text = capture.status_box.info_text.toPlainText()
    assert "Xbus Master 00100B40 with 5 MTx" in text
    assert text.count("MTx-49A53G25") == 5 and "firmware 2.5.1" in text
    assert not capture.form.port_box.isEnabled()  # what is shown is what is recorded
    assert "00300A10 MTx-49A53G25 firmware 2.5.1  → hip" in text  # the body place of each unit
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)
    assert capture.demo is None and capture.session is None and capture.preview.figure is None


def test_record_shows_live_triads_plots_counters_then_opens_the_take(qtbot, capture, window, wait_opened, demo):
    _connect(qtbot, capture)
    capture.record()
    qtbot.waitUntil(lambda: capture.state == "recording", timeout=20_000)
    status = capture.status_box
    assert Path(status.file_label.text().split("writing ")[1]).exists()  # the raw log is written as it records
    qtbot.waitUntil(lambda: _samples(capture) > 150,
                    timeout=20_000)
    updates = capture.plots.updates
    qtbot.waitUntil(lambda: capture.plots.updates >= updates + 10, timeout=5_000)
    assert capture.plots.curve_points() > 50
    assert "samples" in status.counters.text() and "checksum errors 0" in status.counters.text()
    # the five triads on the reference pose turn with the sensors (rotated away from the identity)
    figure = capture.preview.figure
    assert figure is not None and figure.updates > 0
    axes = figure.triads.points.reshape(5, 4, 3)[:, 1:] - figure.origins[:, None]
    assert np.allclose(np.linalg.norm(axes, axis=2), 0.15, atol=1e-6)
    assert not np.allclose(axes, np.eye(3) * 0.15)
    image = window.view3d.plotter.screenshot(return_img=True).astype(int)
    assert ((image[..., 0] > 200) & (image[..., 1] < 80) & (image[..., 2] < 80)).sum() > 10  # red x axes drawn
    capture.stop()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)
    result = capture.last_result
    assert len(result.exports) == 5 and result.status.samples > 150 and result.log.stat().st_size > 0
    wait_opened(window)  # the take opens like any file: the five sensors of the recording
    assert window.session.document.path == capture.last_recording
    assert set(window.session.document.sensor_names) == set(PAPER_SENSORS)
    # back to the preview in the panel, the take in front in the window (issue 24, point 3)
    assert capture.preview.figure is None and "live" not in window.view3d.layers
    updates = capture.plots.updates
    qtbot.waitUntil(lambda: capture.plots.updates >= updates + 5, timeout=5_000)
    window.files.open(demo.c3d)
    qtbot.waitUntil(lambda: window.session.document.path == Path(demo.c3d) and not window.files.loader.busy,
                    timeout=60_000)
    # Capture ▸ Show the live stream: the live figure covers the file opened meanwhile again
    window.capture_state.show_live()
    qtbot.waitUntil(lambda: capture.preview.figure is not None and capture.preview.figure.updates >= 5,
                    timeout=5_000)
    scene = window.view3d.scene
    renderer = window.view3d.plotter.renderer
    assert "markers" in scene.actors and not scene.shown  # the live figure layer covers the body
    assert not any(renderer.HasViewProp(actor) for actor in scene.actors.values())
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)
    assert capture.preview.figure is None and capture.demo is None
    assert scene.shown and all(renderer.HasViewProp(scene.actors[k]) for k in ("markers", "bones"))  # back
    assert scene.actors["markers"].GetVisibility() and scene.actors["bones"].GetVisibility()
    assert "live" not in window.view3d.layers


def test_a_vanished_port_shows_a_message_and_keeps_the_recording(qtbot, capture, window, wait_opened):
    _connect(qtbot, capture, kind="single MTx")
    assert "MTx 00300A10" in capture.status_box.info_text.toPlainText()
    capture.record()
    qtbot.waitUntil(lambda: _samples(capture) > 100,
                    timeout=20_000)
    capture.demo.unplug()  # the cable is pulled
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=30_000)
    assert "was lost" in capture.status_box.message.text() and "kept" in capture.status_box.message.text()
    assert capture.last_result.status.samples > 100 and len(capture.last_result.exports) == 1
    wait_opened(window)
    assert window.session.document.n_frames >= 100


def test_the_preview_shows_the_sensors_after_connect_and_writes_nothing(qtbot, capture):
    _connect(qtbot, capture)
    qtbot.waitUntil(lambda: capture.plots.curve_points() > 50 and capture.preview.figure is not None
                    and capture.preview.figure.updates > 5, timeout=20_000)
    assert capture.state == "connected" and capture.recorder is None and capture.preview.last_status is None
    text = capture.status_box.counters.text()
    assert text.startswith("preview, not recorded; since Connect") and "checksum errors 0" in text
    assert capture.preview.preview_status.samples > 50 and capture.preview.preview_status.dropped == 0
    axes = capture.preview.figure.triads.points.reshape(5, 4, 3)[:, 1:] - capture.preview.figure.origins[:, None]
    assert not np.allclose(axes, np.eye(3) * 0.15)  # the triads turn with the sensors
    assert capture.session.buffer.drain().n_samples == 0  # nothing is collected for a recording
    assert not capture.form.out_root.exists()  # and nothing is written
    assert capture.record_button.isEnabled() and capture.places_button.isEnabled()


def test_record_after_the_preview_starts_at_the_press_and_stop_returns_to_the_preview(qtbot, capture, window,
                                                                                       wait_opened):
    _connect(qtbot, capture)
    qtbot.waitUntil(lambda: capture.preview.preview_status is not None
                    and capture.preview.preview_status.samples > 100, timeout=20_000)
    session = capture.session
    before = int(session.buffer.snapshot(last=1).counter[-1])
    pressed = time.monotonic()
    capture.record_button.click()
    qtbot.waitUntil(lambda: _samples(capture) > 100, timeout=20_000)
    assert capture.status_box.counters.text().startswith("● recording, this take")
    capture.stop_button.click()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)
    first_counter, first_received = capture.recorder.first_sample
    assert first_counter > before and first_received >= pressed  # the take begins after the press
    result = capture.last_result
    report = replay_log(result.log).report  # the raw log holds exactly the take's frames, whole
    assert report.samples == result.status.samples
    assert report.bytes_skipped == 0 and report.unfinished_bytes == 0 and report.dropped == 0
    assert capture.session is session and session.buffer.stats.dropped == 0  # no reconnect, no gap
    updates = capture.plots.updates
    qtbot.waitUntil(lambda: capture.plots.updates >= updates + 5, timeout=5_000)
    assert capture.status_box.counters.text().startswith("preview, not recorded")
    wait_opened(window)


def test_a_vanished_port_during_the_preview_is_a_message_naming_it(qtbot, capture):
    _connect(qtbot, capture, kind="single MTx")
    qtbot.waitUntil(lambda: capture.preview.preview_status is not None
                    and capture.preview.preview_status.samples > 20, timeout=20_000)
    port = capture.session.port_name
    capture.demo.unplug()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=30_000)
    text = capture.status_box.message.text()
    assert port in text and "was lost" in text and "nothing was being recorded" in text
    assert capture.preview.figure is None and capture.session is None and not capture.form.out_root.exists()


def _places_dialog(capture):
    capture.places_button.click()
    dialog = capture.body_places.dialog
    assert dialog is not None and dialog.isVisible()
    return dialog


def _choose(dialog, row: int, place: str) -> None:
    combo = dialog.combos[row]
    combo.setCurrentIndex(combo.findData(place))


def test_body_places_save_load_round_trip_and_are_remembered(qtbot, capture, tmp_path):
    _connect(qtbot, capture)
    dialog = _places_dialog(capture)
    ids = dialog.device_ids
    assert dialog.mapping() == dict(zip(ids, PAPER_SENSORS))  # the demo device's wiring
    swapped = dict(zip(ids, (PAPER_SENSORS[1], PAPER_SENSORS[0], *PAPER_SENSORS[2:])))
    _choose(dialog, 0, PAPER_SENSORS[1])
    _choose(dialog, 1, PAPER_SENSORS[0])
    assert dialog.mapping() == swapped and dialog.message.text() == ""
    assert dialog.save_file(tmp_path / "places.toml")
    assert load_device_mapping(tmp_path / "places.toml") == swapped  # the project's device mapping format
    dialog.set_mapping(dict(zip(ids, PAPER_SENSORS)))
    assert dialog.load_file(tmp_path / "places.toml") and dialog.mapping() == swapped
    dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert not dialog.isVisible() and capture.body_places.places == swapped
    assert capture.model.sensors[:2] == ("left_lower_arm", "hip")  # published to whoever follows the stream
    assert capture.plots.sensor_box.itemText(0) == "left lower arm"
    assert capture.preview.figure.names[:2] == ("left_lower_arm", "hip")
    assert f"{ids[0]} MTx-49A53G25 firmware 2.5.1  → left lower arm" in capture.status_box.info_text.toPlainText()
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)
    _connect(qtbot, capture)  # the same devices again: their places are remembered
    assert capture.body_places.places == swapped and capture.model.sensors[:2] == ("left_lower_arm", "hip")
    assert load_places(capture.settings, ids) == swapped  # under the one device-places key


def test_a_place_given_twice_is_refused_with_a_message(qtbot, capture, tmp_path):
    _connect(qtbot, capture)
    before = dict(capture.body_places.places)
    dialog = _places_dialog(capture)
    ids = dialog.device_ids
    _choose(dialog, 1, "hip")
    assert f"hip is given to {ids[0]} and {ids[1]}" in dialog.message.text()
    assert not dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).isEnabled()
    dialog.accept()
    assert dialog.isVisible() and capture.body_places.places == before
    assert not dialog.save_file(tmp_path / "twice.toml") and not (tmp_path / "twice.toml").exists()
    dialog.reject()
    assert not capture.body_places.set_places({ids[0]: "hip", ids[1]: "hip"})
    assert "hip is given to" in capture.status_box.message.text() and capture.body_places.places == before


def test_a_broken_or_foreign_mapping_file_is_a_message_naming_it(qtbot, capture, tmp_path):
    _connect(qtbot, capture)
    dialog = _places_dialog(capture)
    before = dialog.mapping()
    files = {"broken.toml": ("[[sensors]\ndevice_id = ", "not valid TOML"),
             "other.toml": ('[[sensors]]\ndevice_id = "00B40B91"\nname = "hip"\n', "none of the connected"),
             "odd.toml": (f'[[sensors]]\ndevice_id = "{dialog.device_ids[0]}"\nname = "left_upper_leg"\n',
                          "not one of"),
             "twice.toml": "".join(f'[[sensors]]\ndevice_id = "{did}"\nname = "hip"\n'
                                   for did in dialog.device_ids[:2])}
    files["twice.toml"] = (files["twice.toml"], "hip is given to")
    for name, (text, problem) in files.items():
        (tmp_path / name).write_text(text)
        assert not dialog.load_file(tmp_path / name)
        assert name in dialog.message.text() and problem in dialog.message.text(), dialog.message.text()
        assert dialog.mapping() == before
    assert not dialog.load_file(tmp_path / "missing.toml") and "missing.toml" in dialog.message.text()
    dialog.reject()


def test_the_recording_is_written_with_the_chosen_body_places(qtbot, capture):
    _connect(qtbot, capture)
    ids = [f"{d:08X}" for d in capture.session.info.device_ids]
    places = dict(zip(ids, reversed(PAPER_SENSORS)))
    assert capture.body_places.set_places(places)
    assert capture.preview.figure.names == tuple(reversed(PAPER_SENSORS))  # the triads moved to their places
    capture.record()
    qtbot.waitUntil(lambda: _samples(capture) > 50, timeout=20_000)
    assert not capture.places_button.isEnabled()  # fixed while recording
    capture.stop()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)
    take = capture.last_result.log.parent
    assert load_device_mapping(take / PLACES_FILE) == places
    recording = read_xsens_trial(take)
    assert {track.device_id: track.name for track in recording.sensors} == places


def test_a_wrong_port_is_a_message_naming_it(qtbot, capture, tmp_path):
    capture.form.port_box.setCurrentText(str(tmp_path / "ttyNOPE"))
    capture.connect_button.click()
    qtbot.waitUntil(lambda: capture.state == "idle" and capture.status_box.message.text() != "", timeout=10_000)
    message = capture.status_box.message.text()
    assert "ttyNOPE" in message and "no such serial port" in message


def _record_a_take(qtbot, capture, samples: int = 120):
    capture.record()
    qtbot.waitUntil(lambda: _samples(capture) > samples,
                    timeout=20_000)
    capture.stop()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)


def test_the_capture_dock_keeps_its_width_and_its_file_list_scrolls(qtbot, capture, window):
    """Issue 12, point 5: Connect, Record, Stop and Disconnect never change the dock's width."""
    window.workspaces.switch("capture")
    dock = window.panels["docks"]["Capture"]
    qtbot.waitUntil(dock.isVisible)
    widths = [dock.width()]
    _connect(qtbot, capture)
    widths.append(dock.width())
    _record_a_take(qtbot, capture)
    widths.append(dock.width())
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)
    qtbot.wait(50)
    widths.append(dock.width())
    assert len(set(widths)) == 1, widths
    assert capture.status_box.file_label.text().count("\n") >= 3  # the written files are listed ...
    files_view = capture.status_box.files_view
    assert files_view.height() <= files_view.maximumHeight()  # ... in a scrolling box


def test_a_finished_take_opens_as_its_own_document_and_the_plots_follow_the_preview(qtbot, capture, window, demo,
                                                                                     wait_opened):
    """Issue 12, points 4 and 5: no silent overlay on an unrelated file; the plots show the live stream."""
    window.files.open(demo.c3d)
    wait_opened(window)
    _connect(qtbot, capture)
    plots = window.plots
    qtbot.waitUntil(lambda: plots.live and window.live_plots.ticks > 5, timeout=10_000)
    x, y = plots.curves[("pitch", "thetaNonevirtual")].getData()
    assert x is not None and len(x) > 10 and x.max() <= 0.0  # the newest samples, not the open file
    assert plots.legend_names("pitch") == ["θ̃ (â) live", "θ (ĝ) live"]
    _record_a_take(qtbot, capture)
    qtbot.waitUntil(lambda: window.session.document.path == capture.last_recording and not window.files.loader.busy,
                    timeout=60_000)
    assert window.session.overlay is None  # its own document, not drawn over the C3D file
    assert window.capture_state.last_take.open_as_document
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle" and not plots.live, timeout=10_000)


def test_record_against_the_open_file_draws_the_take_over_it(qtbot, capture, window, demo, wait_opened):
    window.files.open(demo.c3d)
    wait_opened(window)
    capture.against_box.setChecked(True)
    _connect(qtbot, capture)
    _record_a_take(qtbot, capture)
    qtbot.waitUntil(lambda: window.session.overlay is not None and not window.files.loader.busy, timeout=60_000)
    assert window.session.document.path == Path(demo.c3d)
    assert not window.capture_state.last_take.open_as_document


def test_no_file_is_written_on_the_gui_thread_during_a_recording(qtbot, capture, file_writes):
    """Connect, Record, Stop on the demo device: the raw log, the exports and the take's places file are all
    written, and every write (rows, flushes, closes, atomic renames) happened off the GUI thread."""
    takes = capture.form.out_root
    file_writes.start()
    _connect(qtbot, capture)
    capture.record_button.click()
    qtbot.waitUntil(lambda: capture.state == "recording", timeout=20_000)
    qtbot.waitUntil(lambda: _samples(capture) > 150,
                    timeout=20_000)  # a few seconds of ticks draining the stream into the take
    capture.stop_button.click()
    qtbot.waitUntil(lambda: capture.state == "connected" and capture.last_result is not None, timeout=30_000)
    file_writes.stop()
    result = capture.last_result
    assert len(result.exports) == 5 and all(path.stat().st_size > 0 for path in result.exports)
    assert result.log.stat().st_size > 0 and (result.log.parent / PLACES_FILE).exists()
    written = file_writes.paths(under=takes)
    # the hooks saw every kind of write: rows appended to the exports, the raw log, the atomic places file
    assert {str(path) for path in result.exports} <= written and str(result.log) in written
    assert str(result.log.parent / PLACES_FILE) in written
    assert file_writes.on_main_thread() == []
    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=10_000)


def _shown(panel):
    return (panel.connect_button.text(), panel.connect_button.isEnabled(), panel.record_button.isEnabled(),
            panel.stop_button.isEnabled(), panel.places_button.isEnabled(), not panel.form.isHidden())


def test_the_panel_renders_the_models_state_and_ignores_intents_it_does_not_allow(qtbot, capture):
    changes = []
    capture.stateChanged.connect(changes.append)
    for state in ("idle", "connecting", "connected", "starting", "recording", "stopping"):
        if state != "idle":
            capture.model.set_state(state)  # as the panel's own steps would
        want = controls(state)
        assert _shown(capture) == (want.connect_text, want.connect_enabled, want.record_enabled, want.stop_enabled,
                                   want.places_enabled, want.settings_visible), state
    assert changes == ["connecting", "connected", "starting", "recording", "stopping"]
    capture.model.set_state("disconnecting")
    capture.model.set_state("idle")
    for intent in (capture.record, capture.stop, capture.edit_places, capture.disconnect_device):
        intent()  # not allowed while idle: nothing happens
    assert capture.state == "idle" and capture.recorder is None and capture.body_places.dialog is None
    assert not capture.runner.busy and not capture.form.out_root.exists()


def test_closing_while_recording_keeps_the_take_and_writes_it_off_the_gui_thread(qtbot, capture, file_writes):
    _connect(qtbot, capture)
    capture.record()
    qtbot.waitUntil(lambda: _samples(capture) > 50,
                    timeout=20_000)
    recorder = capture.recorder
    file_writes.start()
    capture.shutdown()  # the window closes mid-take
    file_writes.stop()
    exports = recorder.exports.paths
    assert all(path.exists() for path in exports) and recorder.log_path.stat().st_size > 0
    assert {str(path) for path in exports} <= file_writes.paths()  # the last rows and closes were seen ...
    assert file_writes.on_main_thread() == []  # ... off the GUI thread
    assert read_xsens_trial(recorder.out).n_frames >= 50
