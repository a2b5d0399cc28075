"""The Vicon take in the window: its placements by themselves, the units' places proposed and remembered,
the calibration view's numbers equal to `xmodal align`'s, and a file no placements fit still drawn."""

import numpy as np
import pytest

from app.core.motion import MarkerMotion, Provenance
from app.io.c3d.file import write_c3d
from app.paths import resource

def _open_walk(window, qtbot, wait_opened, walk):
    window.open_path(walk / "S02-Trial-Walk-1-vicon.c3d")
    wait_opened(window)
    assert window.session.document.placements.name.startswith("Vicon segments")
    window.files.open_measured(walk)
    controller = window.panels["places"]
    qtbot.waitUntil(lambda: controller.dialog is not None and controller.dialog.isVisible(), timeout=120_000)
    return controller


@pytest.mark.data
def test_vicon_take_units_placed_and_calibrated(make_window, qtbot, wait_opened, shared_data):
    from app.core.calibration import align_recordings, window_frames
    from app.io.xsens.trial import load_device_mapping
    walk = shared_data / "xsens" / "neura_sparse_walk"
    window = make_window()
    controller = _open_walk(window, qtbot, wait_opened, walk)
    dialog = controller.dialog
    assert dialog.mapping() == load_device_mapping("neura_sparse")  # proposed right, no path typed
    assert "same samples as 00B40C44" in dialog.table.item(dialog.device_ids.index("00B40C49"), 2).text()
    dialog.set_place("00B40C45", "hip")
    dialog._accept()
    assert dialog.isVisible() and "hip is given to" in dialog.problem.text()  # a place twice is refused
    dialog.set_place("00B40C45", "left_upper_leg")
    dialog.save_to(window.settings.fileName() + ".devices.toml")
    assert load_device_mapping(window.settings.fileName() + ".devices.toml") == dialog.mapping()
    dialog._accept()
    wait_opened(window, overlay=True)
    assert set(window.session.overlay.signals) == set(load_device_mapping("neura_sparse").values())
    panel = window.panels["calibration"]
    panel.set_windows(score_s=(11.19, 20.74))
    panel.run()
    qtbot.waitUntil(lambda: panel.result is not None, timeout=120_000)
    rows = {r[0]: r for r in panel.rows()}
    assert len(rows) == 9 and "two folds" in panel.summary.text().lower()
    doc = window.session.document
    expected = align_recordings(window.session.overlay.recording, doc.sensors,
                                score=window_frames((11.19, 20.74), doc.rate, doc.n_frames))
    for row in expected.sensors:  # the same numbers as `xmodal align`
        assert rows[row.name.replace("_", " ")][1] == f"{row.rms_pitch_deg:.2f}"
        assert rows[row.name.replace("_", " ")][2] == f"{row.rms_roll_deg:.2f}"
    # Opened again, the same devices get their remembered places without a dialog.
    second = make_window()
    second.open_path(walk / "S02-Trial-Walk-1-vicon.c3d")
    wait_opened(second)
    second.files.open_measured(walk)
    wait_opened(second, overlay=True)
    assert second.panels["places"].dialog is None


def test_placements_menu_and_a_file_no_placements_fit(make_window, qtbot, wait_opened, tmp_path):
    path = tmp_path / "odd.c3d"
    rng = np.random.default_rng(0)
    write_c3d(MarkerMotion(rng.normal(0, 0.2, (60, 3, 3)) + 1.0, ("LASI", "RASI", "TOE"), 100.0,
                           Provenance("t", "test")), path)
    window = make_window()
    window.open_path(path)
    wait_opened(window)
    doc = window.session.document
    assert doc.sensors is None and doc.body.points.shape[1] == 3 and "LPSI (or SACR)" in doc.notice
    assert window.view3d.scene.actors  # the markers are drawn
    assert "fit none of the sensor placements" in window.errors[-1] and "odd.c3d" in window.errors[-1]
    controller = window.panels["places"]
    controller.choose_placements()
    dialog = controller.dialog
    assert "lacks" in dialog.list.item(0).text()
    window.close()


def test_sensor_placements_dialog_rebuilds_the_virtual_sensors(make_window, wait_opened, demo, tmp_path):
    window = make_window()
    window.open_path(demo.c3d)
    wait_opened(window)
    controller = window.panels["places"]
    controller.choose_placements()
    dialog = controller.dialog
    texts = [dialog.list.item(i).text() for i in range(dialog.list.count())]
    assert texts[0].startswith("HDM05 41 markers — fits") and "lacks" in texts[1]
    broken = tmp_path / "broken.toml"
    broken.write_text("[placement]\nkind = 'markers'\n", encoding="utf-8")
    assert not dialog.add_file(broken) and "broken.toml" in dialog.problem.text()
    own = tmp_path / "two.toml"
    text = resource("placements", "hdm05_markers.toml").read_text(encoding="utf-8")
    own.write_text(text.replace('order = ["hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", '
                                '"right_lower_leg"]', 'order = ["hip", "left_lower_leg"]')
                   .replace('name = "HDM05 41 markers"', 'name = "two sensors"'), encoding="utf-8")
    assert dialog.add_file(own)
    dialog._accept()
    assert window.session.document.sensor_names == ("hip", "left_lower_leg")
    assert window.session.document.placements.name == "two sensors"


def test_the_hint_says_what_is_missing_and_nothing_once_both_are_open(window, demo, wait_opened):
    """Issue 24, point 6: "Open a mocap take and its Xsens units" showed with both open."""
    from app.ui.calibration.panel import HINTS
    panel = window.panels["calibration"]
    assert panel.summary.text() == HINTS[0]
    window.files.open(demo.c3d)
    wait_opened(window)
    assert panel.summary.text() == HINTS[1]
    window.files.open_measured(demo.xsens)
    wait_opened(window, overlay=True)
    assert panel.summary.text() == HINTS[2]


def test_a_result_worse_than_its_baseline_is_explained():
    from types import SimpleNamespace

    from app.ui.calibration.panel import worse_than_baseline
    unit = dict(rms_pitch_deg=1.72, rms_roll_deg=2.51, baseline_pitch_deg=1.6, baseline_roll_deg=1.8, spread_deg=2.4)
    result = SimpleNamespace(sensors=[SimpleNamespace(name="pelvis", **unit),
                                      SimpleNamespace(name="left_shank", **dict(unit, rms_pitch_deg=1.0,
                                                                                 rms_roll_deg=1.0))])
    (line,) = worse_than_baseline(result)
    assert line.startswith("pelvis: calibrated 1.72/2.51° is worse than its baseline 1.60/1.80°")
    assert "fit window" in line and "scored frames" in line and "2.4°" in line


@pytest.mark.parametrize("size", [(1280, 720), (1600, 1000)])
def test_the_calibration_table_fits_the_dock_without_scrolling(qtbot, demo_window, size):
    """Issue 24, point 6: the result's columns needed horizontal scrolling at 1280x720 (inspect workspace,
    the calibration view tabbed behind the plots). Every column's header and cells fit; the full numbers
    are in the tooltips."""
    window = demo_window
    window.resize(*size)
    qtbot.waitUntil(lambda: (window.width(), window.height()) == size)
    window.workspaces.switch("inspect")
    dock = window.panels["docks"]["Calibration"]
    dock.show()
    dock.raise_()
    panel = window.panels["calibration"]
    qtbot.waitUntil(panel.isVisible)
    panel.run()
    qtbot.waitUntil(lambda: panel.result is not None, timeout=120_000)
    table = panel.table
    bar, header = table.horizontalScrollBar(), table.horizontalHeader()
    qtbot.waitUntil(lambda: bar.maximum() == 0 and not bar.isVisible(), timeout=5_000)
    width = table.viewport().width()
    for col in range(table.columnCount()):
        left, size_px = header.sectionViewportPosition(col), header.sectionSize(col)
        assert left >= 0 and left + size_px <= width, (table.horizontalHeaderItem(col).text(), left, size_px, width)
        for row in range(table.rowCount()):
            item = table.item(row, col)
            assert table.fontMetrics().horizontalAdvance(item.text()) <= size_px, item.text()  # not cut
            assert item.toolTip(), (row, col)
