"""The retrieval panel: library open/build/cancel, queries, ranked table, filters, paired playback, evaluation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import Qt

from app.core.demo import generate_clip
from app.core.motion import Provenance
from app.core.skeleton import Skeleton, SkeletonMotion
from app.core.features.sets import FEATURE_SETS
from app.io.c3d.file import write_c3d
from app.io.library import MotionLibrary, index_folder
from app.io.loader import sensors_of
from app.state.document import MotionDocument, body_of, document_from_motion
from app.state.retrieval.pairs import PairData
from app.state.retrieval.search import Alignment
from app.ui.view3d.scene import BONE_RADIUS, JOINT_RADIUS, body_size

pytestmark = pytest.mark.gui

CLASSES = ("squat", "jumping_jack", "rotate_arms")
ACTORS = ("bd", "tr")


def write_clips(root: Path, classes=CLASSES, actors=ACTORS, per_actor: int = 2, duration: float = 4.0) -> Path:
    """HDM05-style named C3D clips of the demo performer: class folder, actor in the name."""
    number = 0
    for motion_class in classes:
        for actor in actors:
            for _ in range(per_actor):
                number += 1
                path = root / motion_class / f"HDM_{actor}_{motion_class}_{number:03d}_120.c3d"
                path.parent.mkdir(parents=True, exist_ok=True)
                write_c3d(generate_clip(motion_class, seed=number, duration=duration).markers, path)
    return root


@pytest.fixture(scope="module")
def clip_library(tmp_path_factory) -> tuple[Path, Path]:
    root = write_clips(tmp_path_factory.mktemp("clips"))
    library = tmp_path_factory.mktemp("library")
    index_folder(root, library)
    return root, library


@pytest.fixture
def panels(window):
    window.workspaces.switch("retrieve")  # the retrieval dock is shown in the retrieve workspace
    return window.panels  # MainWindow installs them (app.ui.window.panels.install_panels)


def _open(qtbot, panel, library):
    # the first open compiles the search kernels when numba's cache is cold (a new checkout, a moved module)
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):
        panel.open_library(library)


def _search(qtbot, panel):
    with qtbot.waitSignal(panel.rankingChanged, timeout=60_000):
        panel.search()


def test_current_file_query_ranks_itself_first_with_class_colours_and_filters(qtbot, window, panels, clip_library,
                                                                              wait_opened):
    root, library = clip_library
    panel = panels["retrieval"]
    _open(qtbot, panel, library)
    assert "12 documents" in panel.library_box.label.text() and not panel.library_box.failures.isVisible()
    query_file = sorted((root / "squat").glob("*.c3d"))[0]
    window.files.open(query_file)
    wait_opened(window)
    _search(qtbot, panel)
    table = panel.table
    assert table.row_count() == 12
    assert table.text(0, 4) == query_file.name and float(table.text(0, 1)) == pytest.approx(0, abs=1e-3)
    tip = table.ranking.data(table.ranking.index(0, 2), Qt.ItemDataRole.ToolTipRole)  # full names, whatever
    assert tip.startswith("squat · actor bd") and tip.endswith(query_file.name)  # a column cuts
    distances = [float(table.text(r, 1)) for r in range(12)]
    assert distances == sorted(distances)
    colours = {table.text(r, 2): table.class_colour(r).name() for r in range(12)}
    assert len(set(colours.values())) == 3  # one colour per class
    panel.class_box.setCurrentText("rotate_arms")
    assert len(table.visible_rows()) == 4
    panel.actor_box.setCurrentText("tr")
    assert len(table.visible_rows()) == 2
    assert all(table.text(r, 2) == "rotate_arms" and table.text(r, 3) == "tr"
               for r in table.visible_rows())
    # another feature set re-ranks at once, with the query's features already computed
    query = panel.query
    before = panel.ranking.distances.copy()
    with qtbot.waitSignal(panel.rankingChanged, timeout=30_000):
        panel.feature_box.setCurrentIndex(panel.feature_box.findData("a"))
    assert panel.query is query and not np.allclose(panel.ranking.distances, before)


def test_time_range_query_uses_only_the_selected_frames(qtbot, window, panels, clip_library, wait_opened):
    root, library = clip_library
    panel = panels["retrieval"]
    _open(qtbot, panel, library)
    window.files.open(sorted((root / "jumping_jack").glob("*.c3d"))[0])
    wait_opened(window)
    panel.set_range(0.5, 2.0)
    query_range = window.query_range  # the model the retrieval panel and the plots share
    assert query_range.shown and query_range.span == (0.5, 2.0)
    assert window.plots.query_overlay.visible  # the plots draw it
    _search(qtbot, panel)
    rate = window.session.rate
    assert panel.query.start_frame == round(0.5 * rate)
    assert panel.query.recording.n_frames == round(2.0 * rate) + 1 - round(0.5 * rate)
    assert float(panel.table.text(0, 1)) > 0  # a part of a clip is not the whole clip


def test_selecting_a_hit_plays_both_in_lockstep_along_the_warping_path(qtbot, window, panels, clip_library,
                                                                       wait_opened):
    root, library = clip_library
    panel, paired = panels["retrieval"], panels["paired"]
    _open(qtbot, panel, library)
    window.files.open(sorted((root / "squat").glob("*.c3d"))[0])
    wait_opened(window)
    _search(qtbot, panel)
    assert paired.plotter is None  # no OpenGL view until there is something to show
    with qtbot.waitSignal(panel.hitPlayed, timeout=30_000):
        panel.table.select_row(3)
    assert paired.plotter is not None
    pair = paired.pair
    assert pair.match_document.path.name == panel.table.text(3, 4)
    # paired playback opens as a document tab beside the 3D view: the window keeps its size
    assert window.documents.currentWidget() is paired and paired.isVisible()
    path = pair.alignment.path
    assert tuple(path[0]) == (0, 0) and pair.alignment.cost.shape == (path[-1, 0] + 1, path[-1, 1] + 1)
    assert paired.playing
    qtbot.waitUntil(lambda: paired.step > 5, timeout=10_000)
    paired.pause()
    qf, mf = paired.frames
    i, j = path[paired.step]
    assert qf == round(i * pair.query_document.rate / pair.alignment.rate)
    assert mf == round(j * pair.match_document.rate / pair.alignment.rate)
    # both bodies are drawn at their aligned frames
    left = paired._sides[0].scene.markers.points
    assert np.allclose(left, pair.query_document.body.points[qf], equal_nan=False)
    # the cursor sits on the path; a click near another cell moves playback there
    x, y = paired.cursor.getData()
    assert (x[0] - 0.5, y[0] - 0.5) == (i, j)
    target = path[len(path) * 3 // 4]
    paired.set_step(pair.step_near(*target))
    assert tuple(path[paired.step]) == tuple(target)
    assert paired.slider.value() == paired.step


def test_a_new_result_clears_the_old_pair_and_the_matrix_axes_follow_each_pair(qtbot, window, panels,
                                                                               clip_library, wait_opened):
    """Issue 24, point 3: no stale pair after a new search, no previous pair's axes, opened files in front."""
    root, library = clip_library
    panel, paired = panels["retrieval"], panels["paired"]
    _open(qtbot, panel, library)
    window.files.open(sorted((root / "squat").glob("*.c3d"))[0])
    wait_opened(window)
    shapes = []
    for query_range in (None, (0.5, 2.0)):  # two pairs of different sizes (the whole take, then a part)
        if query_range:
            panel.set_range(*query_range)
        _search(qtbot, panel)
        # a new result: the last result's pair is gone, the view says what to do
        assert paired.pair is None and not paired._sides and not paired.playing
        assert paired.title.text().startswith("Select a hit") and paired.cost_image.image is None
        window.show_document(window.view3d)  # the pair is given while another tab is in front
        with qtbot.waitSignal(panel.hitPlayed, timeout=30_000):
            panel.table.select_row(1)
        cost = paired.pair.alignment.cost
        (x0, x1), (y0, y1) = paired.cost_plot.getViewBox().viewRange()
        assert (x0, x1, y0, y1) == pytest.approx((0, cost.shape[0], 0, cost.shape[1]), abs=0.5)
        shapes.append(cost.shape)
    assert shapes[0][0] > shapes[1][0]
    window.files.open(sorted((root / "rotate_arms").glob("*.c3d"))[0])
    wait_opened(window)
    assert window.documents.currentWidget() is window.view3d  # an opened file comes to the front


def test_build_lists_broken_files_and_cancel_stops_a_long_build(qtbot, panels, tmp_path):
    panel = panels["retrieval"]
    root = write_clips(tmp_path / "clips", classes=("squat",), actors=("bd",), per_actor=2, duration=4.0)
    (root / "squat" / "HDM_bd_squat_099_120.c3d").write_bytes(b"not a c3d file")
    with qtbot.waitSignal(panel.libraryChanged, timeout=60_000):
        panel.build_library(root, tmp_path / "lib")
    assert panel.library_box.failures.isVisible() and panel.library_box.failures.count() == 1
    assert "HDM_bd_squat_099_120.c3d" in panel.library_box.failures.item(0).text()
    assert "1 failed" in panel.library_box.progress_text.text()
    # a long build: cancel after the first file; the window goes on, what was indexed is kept
    many = write_clips(tmp_path / "many", classes=("squat", "walk", "kick"), actors=("bd", "dg"), per_actor=4,
                       duration=4.0)
    with qtbot.waitSignal(panel.library_box.tasks.progress, timeout=60_000):
        panel.build_library(many, tmp_path / "lib2")
    assert panel.library_box.cancel_button.isEnabled()
    panel.library_box.cancel_button.click()
    qtbot.waitUntil(lambda: not panel.library_box.tasks.busy, timeout=60_000)
    assert "cancelled" in panel.library_box.progress_text.text()
    assert "lib2" not in panel.library_box.label.text()  # the cancelled build's result was dropped
    kept = MotionLibrary(tmp_path / "lib2").documents
    assert 1 <= len(kept) < 24


def test_evaluation_view_heat_map_cell_lists_and_plays_pairs_and_exports(qtbot, panels, clip_library, tmp_path):
    _root, library = clip_library
    panel, view, paired = panels["retrieval"], panels["evaluation"], panels["paired"]
    _open(qtbot, panel, library)
    view.actors_edit.setText("tr")
    with qtbot.waitSignal(view.evaluated, timeout=60_000):
        view.run()
    ev = view.result.evaluations[view.feature_set]
    assert ev.confusion.shape == (3, 3) and ev.true_match_distribution.sum() == 6
    assert view.heat_image.image.shape == (3, 3)
    for name in CLASSES:  # a key for the heat map's initials (issue 24, point 5)
        assert f"{view.codes[name]} = {name}" in view.key.text()
    assert view.f_table.rowCount() == 5 and view.f_table.item(3, 0).text() == "average"
    assert view.f_table.item(4, 0).text() == "equal sizes (T = 2)"  # two database documents per class (bd)
    assert "validation needs two or more database actors" in view.status.text()  # bd alone: nothing chosen
    row = int(np.argmax(ev.confusion.diagonal()))
    view.show_cell(row, row)
    assert view.cell_list.count() > 0
    with qtbot.waitSignal(panels["player"].played, timeout=30_000):  # the evaluation calls the pair service
        view.cell_list.setCurrentRow(0)
    q, d, _rank = view.pairs[0]
    records = view.result.collections[view.feature_set].records
    assert paired.pair.match_document.path == Path(records[d].path)
    assert paired.pair.query_document.path == Path(records[q].path)
    written = view.export_to(tmp_path / "export")
    names = {p.name for p in written}
    assert "evaluation.png" in names and "max_f.csv" in names
    assert all(p.stat().st_size > 0 for p in written)


def test_paired_view_creates_its_3d_view_only_when_first_shown(qtbot, make_window):
    window = make_window()
    paired = window.panels["paired"]
    assert not paired.isVisible() and paired.plotter is None
    window.show_document(paired)
    qtbot.waitUntil(lambda: paired.plotter is not None and paired.plotter.interactor.isVisible())
    assert paired.scene_holder.isAncestorOf(paired.plotter.interactor)
    window.show_document(window.view3d)
    window.show_document(paired)
    assert paired.ensure_plotter() is paired.plotter  # one 3D view, however often the tab is shown
    never_shown = make_window()
    never_shown.close()  # the dock never opened: shutting the view down must not need its 3D view
    assert never_shown.panels["paired"].plotter is None


# a stick figure cut from the demo markers: (joint, parent, markers whose mean is the joint)
STICK = (("root", -1, ("LFWT", "RFWT", "LBWT", "RBWT")), ("lknee", 0, ("LKNE",)), ("lankle", 1, ("LANK",)),
         ("rknee", 0, ("RKNE",)), ("rankle", 3, ("RANK",)), ("thorax", 0, ("CLAV", "C7")),
         ("head", 5, ("LFHD", "RFHD", "LBHD", "RBHD")), ("lelbow", 5, ("LELB",)), ("lwrist", 7, ("LWRA",)),
         ("relbow", 5, ("RELB",)), ("rwrist", 9, ("RWRA",)))


GAP, LWRIST = slice(40, 80), 8  # frames (120 Hz) and joint


def _skeleton_document(markers) -> MotionDocument:
    """An ASF/AMC-like skeleton motion (joints only) of the demo performer, with its marker sensors."""
    index = {label: i for i, label in enumerate(markers.labels)}
    joints = np.stack([np.asarray(markers.positions)[:, [index[m] for m in names]].mean(axis=1)
                       for _name, _parent, names in STICK], axis=1)
    joints[GAP, LWRIST] = np.nan  # a gap: that joint and its bone must disappear, not sit at the centroid
    b = len(STICK)
    skeleton = Skeleton(names=tuple(name for name, _p, _m in STICK), parents=np.array([p for _n, p, _m in STICK]),
                        directions=np.tile([0.0, 0.0, 1.0], (b, 1)), lengths=np.ones(b),
                        axes=np.tile([1.0, 0.0, 0.0, 0.0], (b, 1)), dofs=((),) * b,
                        provenance=Provenance("stick figure", "asf"))
    motion = SkeletonMotion(skeleton, joints, np.tile([1.0, 0.0, 0.0, 0.0], joints.shape[:2] + (1,)), markers.rate,
                            Provenance("stick.amc", "amc"), units="m")
    sensors = sensors_of(markers)
    return MotionDocument(Path("stick.amc"), motion, sensors, body_of(motion), None, {})


def test_paired_view_draws_a_skeleton_as_a_framed_body_with_bones(qtbot, window):
    markers = generate_clip("squat", seed=3, duration=4.0).markers.in_units("m")
    skeleton_doc, marker_doc = _skeleton_document(markers), document_from_motion("clip.c3d", markers)
    steps = int(markers.duration * 30) - 1
    path = np.column_stack([np.arange(steps), np.arange(steps)])
    pair = PairData(skeleton_doc, marker_doc, 0, Alignment(np.ones((steps, steps)), path, 1.0, 30.0), "q", "m")
    paired = window.panels["paired"]
    paired.show_pair(pair, play=False)  # while the tab is hidden, as a selected hit does: framed again when shown
    window.show_document(paired)
    renderer = paired._sides[0].renderer

    def framed(fill: float = 0.6) -> bool:  # the pose shown in view, and the body fills it (not a small figure)
        shown = skeleton_doc.body.points[paired.frames[0]]
        extent = np.nanmax(np.abs(_ndc(renderer, shown.reshape(-1, 3))[:, :2]))
        return paired.plotter.interactor.isVisible() and fill < extent < 1

    qtbot.waitUntil(framed)
    for step in range(0, pair.steps, 5):  # the camera follows the body (issue 24, point 1): every pose in view
        paired.set_step(step)
        assert framed(fill=0.4), step  # a squat framed with the standing poses around it: smaller
    skeleton, cloud = paired._sides[0].scene, paired._sides[1].scene
    # bones as tubes and joints as spheres, sized relative to the body, on every edge of the hierarchy
    size = body_size(skeleton_doc.body.points)
    tubes, spheres = skeleton._filters
    assert skeleton.bones.n_lines == len(skeleton_doc.body.edges) == len(STICK) - 1
    assert tubes.GetRadius() == pytest.approx(BONE_RADIUS * size) and 0.005 < tubes.GetRadius() < 0.03
    assert spheres.GetInputConnection(1, 0).GetProducer().GetRadius() == pytest.approx(JOINT_RADIUS * size)
    assert skeleton.actors["bones"].GetMapper().GetInputAlgorithm() is tubes
    # marker documents keep their screen-sized markers and thin edges
    assert cloud.joints is None and cloud.actors["markers"].GetProperty().GetRenderPointsAsSpheres()
    for step in (1, steps // 2, steps - 1):
        # turning the view makes the interactor fit the clipping range to the pose it saw; a later pose
        # must not be cut away by that range (a stale range was what made skeletons look sparse)
        renderer.GetActiveCamera().SetClippingRange(0.01, 0.02)
        paired.set_step(step)
        joints = skeleton_doc.body.points[paired.frames[0]]
        assert np.all(np.abs(_ndc(renderer, joints)[:, 2]) < 1)
    tubes.Update()
    lo, hi = np.array(tubes.GetOutput().GetBounds()).reshape(3, 2).T
    assert np.allclose(lo, joints.min(axis=0) - tubes.GetRadius(), atol=tubes.GetRadius())
    assert np.allclose(hi, joints.max(axis=0) + tubes.GetRadius(), atol=tubes.GetRadius())
    paired.set_step(15)  # query frame 60: inside the gap of the left wrist
    assert not skeleton.visible[LWRIST] and skeleton.bones.n_lines == len(STICK) - 2
    spheres.Update()
    glyphs = np.asarray(spheres.GetOutput().GetPoints().GetData()).reshape(len(STICK), -1, 3)
    assert np.ptp(glyphs[LWRIST], axis=0).max() == 0 and np.ptp(glyphs[LWRIST - 1], axis=0).max() > 0.01


def _ndc(renderer, points: np.ndarray) -> np.ndarray:
    """(N, 3) normalised device coordinates of world points: inside the view and clipping range iff |.| < 1."""
    camera = renderer.GetActiveCamera()
    matrix = camera.GetCompositeProjectionTransformMatrix(renderer.GetTiledAspectRatio(), -1, 1)
    m = np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)])
    clip = np.column_stack([points, np.ones(len(points))]) @ m.T
    return clip[:, :3] / clip[:, 3:4]


@pytest.mark.data
def test_real_units_drawn_over_a_take_query_the_library_on_the_places_they_have(qtbot, window, panels, clip_library,
                                                                               wait_opened, shared_data):
    """The Neura walk's MTw units (hip, thighs, shanks, feet: no forearm units) as the query: levelled, ranked
    on hip and shanks only, the classes that come back named, and a hit plays beside the take."""
    from app.io.xsens.trial import load_device_mapping, read_xsens_trial
    from app.state.device_places import save_places
    root, library = clip_library
    walk = shared_data / "xsens" / "neura_sparse_walk"
    panel = panels["retrieval"]
    _open(qtbot, panel, library)
    window.open_path(walk / "S02-Trial-Walk-1-vicon.c3d")
    wait_opened(window)
    panel.set_source("measured")
    assert panel.query_source.level_box.isVisible()
    panel.search()
    assert "open an Xsens recording beside the take first" in panel.errors[-1]
    mapping = load_device_mapping("neura_sparse")  # remembered, as if given once in the places dialog
    save_places(window.settings, read_xsens_trial(walk).names, mapping)
    window.files.open_measured(walk)
    wait_opened(window, overlay=True)
    _search(qtbot, panel)
    query = panel.query
    assert query.sensors == ("hip", "left_lower_leg", "right_lower_leg") and query.levelled
    status = panel.status.text()
    assert status.startswith("real units beside S02-Trial-Walk-1-vicon.c3d: 12 ranked")
    assert "sensors hip, left_lower_leg, right_lower_leg only" in status and "levelled" in status
    top = [panel.table.text(r, 2) for r in range(10)]
    assert all(f"{c} {top.count(c)}" in status for c in set(top))  # the classes that come back, counted
    panel.query_source.level_box.setChecked(False)  # not levelled: another query, other distances
    before = panel.ranking.distances.copy()
    _search(qtbot, panel)
    assert not panel.query.levelled and not np.allclose(panel.ranking.distances, before)
    with qtbot.waitSignal(panel.hitPlayed, timeout=60_000):
        panel.table.select_row(0)
    pair = panels["paired"].pair
    assert pair.query_document.path.name == "S02-Trial-Walk-1-vicon.c3d"
    assert pair.alignment.cost.shape[0] == len(query.sequences[panel.feature_set])


def test_building_in_the_window_is_xmodal_index_in_a_worker(qtbot, panels, tmp_path, monkeypatch):
    """Issue 12: the window's build runs the indexer `xmodal index` runs (app.io.library.index_folder), off the
    GUI thread, and writes the same library from the same folder."""
    import argparse
    import threading

    import app.state.retrieval.search as rs
    from app.commands import index as index_command

    calls = []

    def spy(*args, **kwargs):
        calls.append(threading.current_thread() is threading.main_thread())
        return index_folder(*args, **kwargs)
    monkeypatch.setattr(rs, "index_folder", spy)
    root = write_clips(tmp_path / "clips", classes=("squat", "kick"), actors=("bd",), per_actor=2, duration=4.0)
    panel = panels["retrieval"]
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):
        panel.build_library(root, tmp_path / "window-lib")
    assert calls == [False], "the window's build ran index_folder once, in a worker thread"
    parser = argparse.ArgumentParser()
    index_command.add_arguments(parser)
    assert index_command.run(parser.parse_args([str(root), "--out", str(tmp_path / "cli-lib"), "--quiet"])) == 0
    window_lib, cli_lib = MotionLibrary(tmp_path / "window-lib"), MotionLibrary(tmp_path / "cli-lib")
    assert len(window_lib.documents) == len(cli_lib.documents) == 4
    assert [(d.path, d.content_hash, d.frames) for d in window_lib.documents] == \
        [(d.path, d.content_hash, d.frames) for d in cli_lib.documents]
    assert window_lib.rate == cli_lib.rate


def test_building_a_library_and_searching_say_what_they_do_and_how_far(qtbot, panels, tmp_path):
    """Issue 24, point 2: no wait without feedback. Every step of a build (indexing, preparing each feature
    set: the first may compile) and a search shows what it does and how far along; no "1 / 1" is left."""
    root = write_clips(tmp_path / "clips", classes=("squat", "kick"), actors=("bd",), per_actor=2, duration=4.0)
    panel = panels["retrieval"]
    box = panel.library_box
    seen = []
    box.tasks.progress.connect(lambda done, total, _m: seen.append((box.progress_text.text(), box.progress.text())))
    with qtbot.waitSignal(panel.libraryChanged, timeout=120_000):
        panel.build_library(root, tmp_path / "lib")
        assert box.progress_text.text().startswith("reading ")  # before the first report
    assert seen and all(text for text, _bar in seen)
    preparing = [text for text, _bar in seen if text.startswith("preparing the ")]
    assert len(preparing) == len(FEATURE_SETS) and preparing[0].endswith(f"(1/{len(FEATURE_SETS)}) …")
    assert all("/" in bar for _text, bar in seen)  # the bar counts while busy
    assert box.progress.text() == ""  # and says nothing when done ("1 / 1" was left)
    window = panel.window()
    window.files.open(sorted((root / "squat").glob("*.c3d"))[0])
    qtbot.waitUntil(lambda: window.session.document is not None and not window.files.loader.busy, timeout=60_000)
    with qtbot.waitSignal(panel.rankingChanged, timeout=60_000):
        panel.search()
        assert panel.status.text() == "searching 4 documents …"
    assert "4 ranked" in panel.status.text()


def test_the_search_warm_up_reports_its_steps_and_ends_quiet(qtbot, panels):
    """Issue 24, point 2: the kernels are compiled in the background (the launcher starts this after the
    first paint), each step said in the panel, nothing left when done."""
    panel = panels["retrieval"]
    steps = []
    panel.warm_up.status.connect(steps.append)
    panel.warm_up.start()
    assert panel.warm_up.running
    qtbot.waitUntil(lambda: not panel.warm_up.running, timeout=180_000)
    assert [s for s in steps if s.startswith("preparing the search")] and steps[-1] == ""
    assert panel.status.text() == ""


def test_the_library_opened_last_is_opened_again_next_session(qtbot, make_window, clip_library):
    """Issue 24, point 5: the library reopened next session, the dialogs starting beside it."""
    _root, library = clip_library
    first = make_window()
    _open(qtbot, first.panels["retrieval"], library)
    assert first.settings.value("retrieval/library") == str(library)
    second = make_window()
    panel = second.panels["retrieval"]
    qtbot.waitUntil(lambda: panel.opened is not None, timeout=120_000)
    assert str(panel.opened.folder) == str(library)
    assert panel.library_box.last_folder == str(library.parent)


@pytest.fixture(scope="module")
def three_actor_library(tmp_path_factory) -> Path:
    root = write_clips(tmp_path_factory.mktemp("clips3"), actors=("bd", "bk", "tr"), per_actor=1, duration=4.0)
    library = tmp_path_factory.mktemp("library3")
    index_folder(root, library)
    return library


def _header(table) -> list[str]:
    return [table.horizontalHeaderItem(c).text() for c in range(table.columnCount())]


def test_evaluation_view_shows_the_papers_protocol_beside_the_validated_one_with_chance(qtbot, panels,
                                                                                      three_actor_library):
    from app.core.retrieval.chance import chance_max_f

    panel, view = panels["retrieval"], panels["evaluation"]
    _open(qtbot, panel, three_actor_library)
    view.actors_edit.setText("tr")
    with qtbot.waitSignal(view.evaluated, timeout=120_000):
        view.run()
    header = _header(view.f_table)
    assert header[:3] == ["class", "T", "chance"]
    assert header[3:] == ["paper v_a", "paper v_â", "paper v_ĝ", "validated v_a", "validated v_â", "validated v_ĝ"]
    validated = view.result.validated
    assert validated.note == "" and set(validated.test) == {"a", "ahat", "ghat"}
    # chosen on the database actors bd and bk only: one fold each
    assert all(s.sets == (fs,) for fs, s in validated.settings.items())
    rows = {view.f_table.item(r, 0).text(): [view.f_table.item(r, c).text() for c in range(len(header))]
            for r in range(view.f_table.rowCount())}
    # three classes, two database documents each (bd, bk): T = 2 of N = 6
    assert rows["squat"][1:3] == ["2", f"{chance_max_f(2, 6):.2f}"]
    paper, tuned = view.result.evaluations["ghat"], validated.test["ghat"]
    assert rows["average"][5] == f"{paper.mean_max_f:.2f}" and rows["average"][8] == f"{tuned.mean_max_f:.2f}"
    assert "equal sizes (T = 2)" in rows
    assert "paper's protocol" in view.status.text() and "validated" in view.status.text()
