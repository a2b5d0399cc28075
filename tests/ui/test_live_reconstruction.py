"""Live reconstruction in the window: from Connect on, the demo device performs a held-out HDM05 actor's arm
circles and the reconstructed body in the 3D view moves with its units (issue 21)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from app.core import rotations
from app.state.capture import reconstruction as rec
from app.state.capture.device import DEMO_PORT

pytestmark = pytest.mark.gui
MOTION = "cut_amc/rotateArmsBothBackward1Reps/HDM_tr_rotateArmsBothBackward1Reps_014_120.amc"


@pytest.fixture(scope="module")
def library(shared_data, tmp_path_factory) -> Path:
    """Arm circles and squats of actors other than tr (links to the shared data), with the ASF folder."""
    root = tmp_path_factory.mktemp("reconstruction_library")
    (root / "asf").mkdir()
    for asf in (shared_data / "hdm05" / "asf").glob("*.asf"):
        (root / "asf" / asf.name).symlink_to(asf)
    for motion_class, actors in (("rotateArmsBothBackward1Reps", ("bd", "bk", "dg", "mm")), ("squat1Reps", ("bd",))):
        (root / motion_class).mkdir()
        for amc in sorted((shared_data / "hdm05" / "cut_amc" / motion_class).glob("*.amc")):
            if amc.name.split("_")[1] in actors:
                (root / motion_class / amc.name).symlink_to(amc)
    return root


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def test_the_reconstructed_body_follows_the_demo_devices_units(qtbot, window, library, shared_data):
    from app.io.mtx.signals import load_signals

    live, capture, state = window.panels["reconstruction"], window.panels["capture"], window.reconstruction_state
    assert state.status == rec.NO_LIBRARY  # says what to do
    live.choose_library(str(library))
    assert window.settings.value("reconstruction/library") == str(library)  # remembered
    assert state.status == rec.NO_DEVICE
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_button.click()
    qtbot.waitUntil(lambda: capture.state == "connected", timeout=30_000)
    rate = capture.session.configuration.sample_rate_hz
    capture.demo.device.perform(load_signals(str(shared_data / "hdm05" / MOTION), rate, 5))
    qtbot.waitUntil(lambda: capture.demo.device.switched_at is not None, timeout=10_000)
    qtbot.waitUntil(lambda: live.layer is not None, timeout=300_000)  # the knowledge base is built once
    layer = live.layer
    assert window.view3d.layers["reconstruction"] is layer and layer.attached  # over the preview's figure
    assert not window.view3d.layers["live"].attached
    switched = capture.demo.device.switched_at
    # a second into the motion, 15 poses on screen (on a loaded machine the worker answers batches of frames)
    qtbot.waitUntil(lambda: sum(p.counter >= switched + rate for p, _ in list(layer.rendered)) >= 15,
                    timeout=300_000)
    drawn = [pose for pose, _ in list(layer.rendered) if pose.counter >= switched + rate]
    assert state.published >= len(drawn) and len(state.drawn) >= len(drawn)

    # the poses change over time: the arms circle
    skeleton = live.live.skeleton
    wrist = np.array([p.joints[skeleton.index("lwrist")] for p in drawn])
    assert np.ptp(wrist, axis=0).max() > 0.25  # metres

    # the reconstructed left forearm points where the left lower-arm unit's x axis (along the forearm) points
    radius, humerus = skeleton.index("lradius"), skeleton.index("lhumerus")
    forearm = np.array([p.joints[radius] - p.joints[humerus] for p in drawn])
    unit = live.live.names.index("left_lower_arm")
    quats = np.array([p.sensor_quats[unit] for p in drawn])
    sensor_x = rotations.rotate(quats, np.tile([1.0, 0.0, 0.0], (len(quats), 1)))
    matched = np.median(_angle_deg(forearm, sensor_x))
    shifted = np.median(_angle_deg(forearm, np.roll(sensor_x, len(sensor_x) // 2, axis=0)))
    # the shifted control depends on which poses a loaded machine drew (batches cluster them on the circle): it
    # must be clearly worse than the matched one, by a margin that held at load 2-15 (16 vs 30 degrees at worst)
    assert matched < 35.0 and matched < 0.75 * shifted, (matched, shifted)
    # and the triad is drawn on that forearm
    spot = np.array([p.sensor_positions[unit] for p in drawn])
    np.testing.assert_allclose(spot, np.array([p.joints[humerus] + 0.5 * (p.joints[radius] - p.joints[humerus])
                                               for p in drawn]), atol=1e-9)

    # the confidence is shown, and the state without a similar motion says so
    text = layer.readout_text
    assert ("confidence 0." in text or "confidence 1.00" in text or rec.NOT_SIMILAR.upper() in text), text
    assert any(p.similar and p.confidence > 0 for p in drawn)
    live.timer.stop()  # no newer pose overwrites the one shown next
    layer.show(replace(drawn[-1], similar=False, confidence=0.0))
    assert rec.NOT_SIMILAR.upper() in layer.readout_text
    live.timer.start()

    capture.disconnect_device()
    qtbot.waitUntil(lambda: capture.state == "idle", timeout=30_000)
    qtbot.waitUntil(lambda: state.status == rec.NO_DEVICE, timeout=10_000)
    assert "reconstruction" not in window.view3d.layers and live.layer is None
