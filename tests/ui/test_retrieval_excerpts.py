"""The retrieval panel's excerpt search: the k best excerpts of long takes, played against the query from the
excerpt's start, and the long take opened at the excerpt."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import Qt

from app.core.demo import generate_clip, generate_sequence
from app.core.dtw.excerpt.rule import ExcerptRule
from app.io.c3d.file import write_c3d
from app.io.library import MotionLibrary, index_folder
from app.io.library.excerpt_search import search_excerpts

pytestmark = pytest.mark.gui


def write_long_take(path: Path, classes=("jumping_jack", "squat", "rotate_arms"), seconds: float = 5.0,
                    seed: int = 7) -> Path:
    """One C3D of ``classes`` played in order by one demo performer."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_c3d(generate_sequence(classes, seconds=seconds, seed=seed).markers, path)
    return path


@pytest.fixture(scope="module")
def take_library(tmp_path_factory) -> tuple[Path, Path, Path]:
    root = tmp_path_factory.mktemp("takes")
    long_take = write_long_take(root / "long" / "long_take.c3d")  # jumping jack, squat, rotate arms; 5 s each
    for number, motion_class in enumerate(("squat", "jumping_jack"), start=1):
        (root / motion_class).mkdir()
        write_c3d(generate_clip(motion_class, seed=20 + number, duration=4.0).markers,
                  root / motion_class / f"{motion_class}_{number}.c3d")
    query = tmp_path_factory.mktemp("query") / "squat_query.c3d"  # not in the library
    write_c3d(generate_clip("squat", seed=11, duration=4.0).markers, query)
    library = tmp_path_factory.mktemp("library")
    index_folder(root, library)
    return long_take, query, library


def _open_in_retrieval(qtbot, window, library, query, wait_opened):
    """The retrieve workspace with ``library`` open and ``query`` the open file; the retrieval panel."""
    window.workspaces.switch("retrieve")
    panel = window.panels["retrieval"]
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):
        panel.open_library(library)
    window.files.open(query)
    wait_opened(window)
    return panel


def _find_excerpts(qtbot, window, take_library, wait_opened):
    long_take, query, library = take_library
    panel = _open_in_retrieval(qtbot, window, library, query, wait_opened)
    panel.set_mode("excerpts")
    assert panel.excerpt_search.table.isVisible() and not panel.table.isVisible()
    with qtbot.waitSignal(panel.rankingChanged, timeout=180_000):
        panel.search()
    return panel


def test_excerpt_hits_are_the_libraries_with_their_times(qtbot, window, take_library, wait_opened):
    panel = _find_excerpts(qtbot, window, take_library, wait_opened)
    collection = MotionLibrary(take_library[2]).features(panel.feature_set)
    expected, _ = search_excerpts(collection, panel.query.sequences[panel.feature_set], 10)
    hits = window.retrieval_state.excerpts.hits
    assert [(h.record.path, h.excerpt) for h in hits] == [(h.record.path, h.excerpt) for h in expected]
    table = panel.excerpt_search.table
    # the 15 s take holds several separate excerpts, each a third to three times as long as the 4 s query
    assert table.row_count() == len(expected) >= 5
    n = len(panel.query.sequences[panel.feature_set])
    shortest, longest = ExcerptRule().frames(n)
    assert all(shortest <= h.excerpt.end - h.excerpt.start + 1 <= longest for h in expected)
    for row, hit in enumerate(expected):
        assert table.text(row, 0) == str(row + 1) and float(table.text(row, 1)) == pytest.approx(hit.cost, abs=1e-3)
        start, end = map(float, table.text(row, 3).split("–"))
        assert (start, end) == (pytest.approx(hit.start_s, abs=0.005), pytest.approx(hit.end_s, abs=0.005))
        assert table.text(row, 4) == Path(hit.record.path).name and table.text(row, 2) == hit.record.label
    assert hits[0].record.name == "long_take.c3d" or hits[0].record.label == "squat"
    assert "excerpts by subsequence DTW (per-frame cost, tempo 1/3x to 3x)" in panel.status.text()
    assert not panel.class_box.isEnabled()  # the filters are for rankings
    # another rule: the window searches with it, as the command line would
    classic = ExcerptRule(2, "accumulated")
    panel.excerpt_search.set_rule(classic)
    with qtbot.waitSignal(panel.rankingChanged, timeout=180_000):
        panel.search()
    expected, _ = search_excerpts(collection, panel.query.sequences[panel.feature_set], 10, rule=classic)
    hits = window.retrieval_state.excerpts.hits
    assert [h.excerpt for h in hits] == [h.excerpt for h in expected]
    assert all(h.rule == classic for h in hits) and "accumulated cost" in panel.status.text()
    panel.set_mode("documents")
    assert panel.table.isVisible() and not panel.excerpt_search.table.isVisible() and panel.class_box.isEnabled()
    assert not panel.excerpt_search.rule_box.isEnabled()
    panel.set_mode("excerpts")
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):  # another library: its hits would index it
        panel.open_library(take_library[2])
    assert panel.excerpt_search.table.row_count() == 0 and window.retrieval_state.excerpts is None


def test_an_excerpt_plays_from_its_start_and_opens_the_take_there(qtbot, window, take_library, wait_opened):
    panel = _find_excerpts(qtbot, window, take_library, wait_opened)
    paired = window.panels["paired"]
    hits = window.retrieval_state.excerpts.hits
    row = next(r for r, h in enumerate(hits) if h.record.name == "long_take.c3d" and h.start_s > 1)
    hit = hits[row]
    with qtbot.waitSignal(panel.hitPlayed, timeout=30_000):
        panel.excerpt_search.table.select_row(row)
    pair = paired.pair
    assert pair.match_document.path.name == "long_take.c3d" and "excerpt" in paired.title.text()
    path = pair.alignment.path
    assert tuple(path[0]) == (0, 0) and path[-1, 1] == hit.excerpt.end - hit.excerpt.start
    rate = pair.match_document.rate
    assert pair.match_start == round(hit.start_s * rate)
    frames = np.array([pair.frames_at(s) for s in range(pair.steps)])
    assert frames[0, 1] == pair.match_start and frames[:, 1].max() <= round(hit.end_s * rate)
    paired.pause()
    paired.set_step(0)
    assert paired.frames[1] == pair.match_start  # the take is shown at the excerpt's first frame
    right = paired._sides[1].scene.markers.points
    assert np.allclose(right, pair.match_document.body.points[pair.match_start])
    # open the long take at the excerpt (the button acts on the selected row)
    assert panel.excerpt_search.table.open_button.isEnabled()
    qtbot.mouseClick(panel.excerpt_search.table.open_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.session.document is not None
                    and window.session.document.path.name == "long_take.c3d" and not window.files.loader.busy,
                    timeout=60_000)
    assert window.session.frame == round(hit.start_s * window.session.rate) > 0


@pytest.mark.parametrize("mode", ["documents", "excerpts"])
def test_the_window_and_xmodal_query_find_the_same_with_a_sensor_subset(qtbot, window, take_library, wait_opened,
                                                                         monkeypatch, capsys, mode):
    """Issue 20: the lower-body subset checked in the panel is ``--sensors`` on the command line, in both modes:
    the same documents or excerpts, in the same order, with the same costs bit for bit."""
    from app.main import main
    from app.state.retrieval import service

    _long_take, query, library = take_library
    panel = _open_in_retrieval(qtbot, window, library, query, wait_opened)
    lower = ("hip", "left_lower_leg", "right_lower_leg")
    panel.query_source.set_sensors(lower)
    panel.set_mode(mode)
    with qtbot.waitSignal(panel.rankingChanged, timeout=180_000):
        panel.search()
    assert panel.query.sensors == lower and "hip, left_lower_leg, right_lower_leg only" in panel.status.text()
    found = []
    real = service.search
    monkeypatch.setattr(service, "search", lambda *a, **kw: found.append(real(*a, **kw)) or found[-1])
    argv = ["query", str(query), "--library", str(library), "--set", panel.feature_set, "-k", "10",
            "--sensors", *lower] + (["--excerpts"] if mode == "excerpts" else [])
    assert main(argv) == 0 and "sensors hip left_lower_leg right_lower_leg" in capsys.readouterr().out
    cli = found[0]
    if mode == "excerpts":
        hits = panel.state.excerpts.hits  # the window's retrieval model
        assert [(h.record.path, h.excerpt) for h in hits] == [(h.record.path, h.excerpt) for h in cli.hits]
        assert hits
    else:
        results = panel.state.results
        k = len(cli.ranking.indices)
        assert results.indices[:k].tolist() == cli.ranking.indices.tolist()
        assert np.asarray(results.distances[:k]).tobytes() == cli.ranking.distances.tobytes()
