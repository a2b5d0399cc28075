"""Issue 24, point 2 (done when): a GUI test watches the status while a library is built and searched.

A timer samples the panel the way a user looks at it: at every sample while the build or the search runs,
the panel shows, visibly, what it is doing (a non-empty line) and, for the build, a bar. No duration is
asserted (timings are benchmarks' business: benchmarks/bench_first_search.py); what is asserted is that
there is no moment of a wait without visible progress.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from PySide6.QtCore import QTimer

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d

pytestmark = pytest.mark.gui

SAMPLE_MS = 50  # ten samples in every half second of a wait


def _write_clips(root: Path) -> Path:
    for number, motion in enumerate(("squat", "squat", "kick", "kick", "jumping_jack"), start=1):
        path = root / motion / f"HDM_bd_{motion}_{number:03d}_120.c3d"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_c3d(generate_clip(motion, seed=number, duration=4.0).markers, path)
    return root


class StatusWatcher:
    """Samples ``panel`` every :data:`SAMPLE_MS` ms: (what runs, the text shown, whether it is visible)."""

    def __init__(self, panel):
        self.panel, self.samples = panel, []
        self.timer = QTimer()
        self.timer.setInterval(SAMPLE_MS)
        self.timer.timeout.connect(self.sample)
        self.timer.start()

    def sample(self) -> None:
        box, panel = self.panel.library_box, self.panel
        if box.tasks.busy:
            shown = box.progress_text.isVisible() and box.progress.isVisible()
            self.samples.append(("library", box.progress_text.text(), shown))
        if panel.search_tasks.busy:
            self.samples.append(("search", panel.status.text(), panel.status.isVisible()))

    def stop(self) -> None:
        self.timer.stop()


def test_no_moment_of_building_or_searching_without_visible_progress(qtbot, window, tmp_path):
    window.workspaces.switch("retrieve")
    panel = window.panels["retrieval"]
    root = _write_clips(tmp_path / "clips")
    watcher = StatusWatcher(panel)
    try:
        with qtbot.waitSignal(panel.libraryChanged, timeout=180_000):
            panel.build_library(root, tmp_path / "new library")
        window.files.open(sorted((root / "squat").glob("*.c3d"))[0])
        qtbot.waitUntil(lambda: window.session.document is not None and not window.files.loader.busy,
                        timeout=60_000)
        with qtbot.waitSignal(panel.rankingChanged, timeout=120_000):
            panel.search()
    finally:
        watcher.stop()
    building = [s for s in watcher.samples if s[0] == "library"]
    searching = [s for s in watcher.samples if s[0] == "search"]
    assert building, "the build was never seen running"  # the watcher saw the build (5 files, 5 feature sets)
    silent = [s for s in watcher.samples if not s[1].strip() or not s[2]]
    assert not silent, f"{len(silent)} of {len(watcher.samples)} samples showed no progress: {silent[:3]}"
    assert all(text.startswith("searching ") for _what, text, _shown in searching)
    assert "5 ranked" in panel.status.text()
