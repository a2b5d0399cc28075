"""Query by performance, the whole path: simulator -> record -> query -> select a hit -> paired playback."""

from __future__ import annotations

import numpy as np
import pytest

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d
from app.io.library import index_folder
from app.state.capture.device import DEMO_PORT

pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def demo_class_library(tmp_path_factory):
    """One 4 s clip per class of the demo performer, HDM05-style names (actor bd)."""
    root = tmp_path_factory.mktemp("clips")
    for number, motion_class in enumerate(("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick"), 1):
        path = root / motion_class / f"HDM_bd_{motion_class}_{number:03d}_120.c3d"
        path.parent.mkdir(parents=True)
        write_c3d(generate_clip(motion_class, seed=number, duration=4.0).markers, path)
    library = tmp_path_factory.mktemp("library")
    index_folder(root, library)
    return library


def test_record_on_the_simulator_then_ranked_matches_and_paired_playback(qtbot, window, demo_class_library,
                                                                          tmp_path, wait_opened):
    panels = window.panels  # the window installs them
    capture, retrieval, paired = panels["capture"], panels["retrieval"], panels["paired"]
    capture.form.set_out_root(tmp_path / "takes")
    with qtbot.waitSignal(retrieval.libraryChanged, timeout=120_000):  # a cold numba cache compiles
        retrieval.open_library(demo_class_library)
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_button.click()
    qtbot.waitUntil(lambda: capture.state == "connected", timeout=30_000)
    capture.record_button.click()
    qtbot.waitUntil(lambda: capture.preview.last_status is not None and capture.preview.last_status.samples >= 250,
                    timeout=30_000)
    # pressing stop: the take is written, opened, and becomes the query of a search by itself
    with qtbot.waitSignal(retrieval.rankingChanged, timeout=60_000):
        capture.stop_button.click()
    assert retrieval.source == "recording" and retrieval.query.name == str(capture.last_recording)
    assert retrieval.query.recording.n_frames >= 250
    table = retrieval.table
    assert table.row_count() == 6
    distances = [float(table.text(r, 1)) for r in range(6)]
    assert distances == sorted(distances) and np.isfinite(distances).all()
    wait_opened(window)
    # select the best hit: the live recording (triads on the reference pose) beside the mocap clip
    with qtbot.waitSignal(retrieval.hitPlayed, timeout=30_000):
        table.select_row(0)
    pair = paired.pair
    assert pair.query_document.is_inertial and pair.match_document.body is not None
    assert pair.match_document.path.name == table.text(0, 4)
    qtbot.waitUntil(lambda: paired.step >= 10, timeout=10_000)
    left = paired._sides[0].figure
    assert left is not None and left.updates > 0
    qf, mf = paired.frames
    assert 0 <= qf < pair.query_document.n_frames and 0 <= mf < pair.match_document.n_frames
    paired.pause()
