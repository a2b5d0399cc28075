"""Issue 24, point 5: the retrieval tables fit the panel at 1280x720 (every column's header inside the
viewport, no horizontal scrolling), the rows' tooltips hold the full names, and the dock can be widened to
show a long class name whole."""

from __future__ import annotations

from pathlib import Path

import pytest
from PySide6.QtCore import Qt

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d
from app.io.library import index_folder

pytestmark = pytest.mark.gui

LONG_CLASS = "rotateArmsBothBackward1Reps"  # the longest HDM05 class names run to 27 characters


@pytest.fixture(scope="module")
def long_named_library(tmp_path_factory) -> tuple[Path, Path]:
    """HDM05-named clips whose class and file names are as long as the real ones."""
    root = tmp_path_factory.mktemp("long_clips")
    for number, (label, motion) in enumerate([(LONG_CLASS, "rotate_arms"), (LONG_CLASS, "rotate_arms"),
                                              ("jumpingJack1Reps", "jumping_jack"), ("squat1Reps", "squat")]):
        path = root / label / f"HDM_bd_{label}_{number + 1:03d}_120.c3d"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_c3d(generate_clip(motion, seed=number + 1, duration=4.0).markers, path)
    library = tmp_path_factory.mktemp("long_library")
    index_folder(root, library)
    return root, library


def _headers_inside(qtbot, view) -> None:
    bar = view.horizontalScrollBar()  # nothing to scroll to: the scroll bar is laid out on the next events
    qtbot.waitUntil(lambda: bar.maximum() == 0 and not bar.isVisible(), timeout=5_000)
    header, width = view.horizontalHeader(), view.viewport().width()
    model = view.model()
    for col in range(model.columnCount()):
        left, size = header.sectionViewportPosition(col), header.sectionSize(col)
        name = model.headerData(col, Qt.Orientation.Horizontal)
        assert left >= 0 and left + size <= width, (name, left, size, width)
        assert size >= header.fontMetrics().horizontalAdvance(name), (name, size)  # the header itself whole


@pytest.mark.parametrize("size", [(1280, 720), (1600, 1000)])
def test_the_ranked_table_fits_the_panel_and_its_tooltips_hold_the_full_names(qtbot, window, long_named_library,
                                                                             size):
    window.resize(*size)
    qtbot.waitUntil(lambda: (window.width(), window.height()) == size)
    window.workspaces.switch("retrieve")
    panel = window.panels["retrieval"]
    root, library = long_named_library
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):
        panel.open_library(library)
    query = sorted((root / "squat1Reps").glob("*.c3d"))[0]
    window.files.open(query)
    qtbot.waitUntil(lambda: window.session.document is not None and not window.files.loader.busy, timeout=60_000)
    with qtbot.waitSignal(panel.rankingChanged, timeout=60_000):
        panel.search()
    table = panel.table
    qtbot.waitUntil(lambda: table.isVisible() and table.row_count() == 4)
    _headers_inside(qtbot, table)
    model = table.ranking
    for row in range(table.row_count()):
        tip = model.data(model.index(row, 2), Qt.ItemDataRole.ToolTipRole)
        record = model.records[model.documents[row]]
        assert tip.startswith(f"{record.label} · actor bd") and tip.endswith(record.name)
        assert model.data(model.index(row, 4), Qt.ItemDataRole.ToolTipRole) == tip  # on every cell
    # the dock can be widened: the class and the file get the room (the class whole when both fit)
    dock = window.panels["docks"]["Retrieval"]
    class_before, file_before = table.columnWidth(2), table.columnWidth(4)
    assert class_before < table.fontMetrics().horizontalAdvance(LONG_CLASS)  # cut (elided) in the narrow dock
    window.resizeDocks([dock], [dock.width() + 300], Qt.Orientation.Horizontal)
    qtbot.waitUntil(lambda: table.columnWidth(2) > class_before and table.columnWidth(4) > file_before,
                    timeout=5_000)
    _headers_inside(qtbot, table)
    widest_file = max(table.fontMetrics().horizontalAdvance(table.text(r, 4)) for r in range(table.row_count()))
    if table.viewport().width() >= sum(table.columnWidth(c) for c in (0, 1, 3)) + 2 * widest_file:
        assert table.columnWidth(2) >= table.fontMetrics().horizontalAdvance(LONG_CLASS)


def test_the_excerpt_table_fits_the_panel_at_1280x720(qtbot, window):
    """The excerpt table sized from hits with long names keeps every column inside the panel."""
    from types import SimpleNamespace  # hits as the excerpt search makes them: cost, start_s, end_s, record
    window.resize(1280, 720)
    qtbot.waitUntil(lambda: (window.width(), window.height()) == (1280, 720))
    window.workspaces.switch("retrieve")
    panel = window.panels["retrieval"]
    panel.set_mode("excerpts")
    table = panel.excerpt_search.table
    qtbot.waitUntil(table.isVisible)
    record = SimpleNamespace(label=LONG_CLASS, actor="bd", name=f"HDM_bd_{LONG_CLASS}_001_120.c3d",
                             path=f"/data/{LONG_CLASS}/HDM_bd_{LONG_CLASS}_001_120.c3d")
    hits = [SimpleNamespace(record=record, cost=1.5 + i, start_s=10.0 * i, end_s=10.0 * i + 3.25) for i in range(10)]
    table.show_hits(hits)
    _headers_inside(qtbot, table.view)
    tip = table.model.data(table.model.index(0, 4), Qt.ItemDataRole.ToolTipRole)
    assert tip.startswith(f"{LONG_CLASS} · actor bd · 0.00–3.25 s") and tip.endswith(record.name)
