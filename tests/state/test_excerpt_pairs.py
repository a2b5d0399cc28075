"""Excerpt search for the window, without Qt: the hits are the io layer's, and an excerpt's pair plays the
query against the excerpt's frames of the long take along their DTW path, from the excerpt's start."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from app.core.demo import generate_clip, generate_sequence
from app.core.dtw.excerpt.search import find_excerpts
from app.core.retrieval.settings import sensor_columns
from app.io.c3d.file import write_c3d
from app.io.library import MotionLibrary, index_folder
from app.io.library.excerpt_search import search_excerpts
from app.io.loader import load_motion, sensors_of
from app.state.retrieval import excerpts as rx
from app.state.retrieval.query import make_query

LONG_TAKE = ("jumping_jack", "squat", "rotate_arms")  # 5 s each: the squat is at 5-10 s


def write_long_take(path: Path, classes=LONG_TAKE, seconds: float = 5.0,
                    seed: int = 7) -> Path:
    """One C3D of ``classes`` played in order by one demo performer."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_c3d(generate_sequence(classes, seconds=seconds, seed=seed).markers, path)
    return path


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    root = tmp_path_factory.mktemp("takes")
    write_long_take(root / "long" / "long_take.c3d")
    (root / "jumping_jack").mkdir()
    write_c3d(generate_clip("jumping_jack", seed=3, duration=4.0).markers, root / "jumping_jack" / "jj_3.c3d")
    query_file = tmp_path_factory.mktemp("query") / "squat_query.c3d"  # not in the library
    write_c3d(generate_clip("squat", seed=11, duration=4.0).markers, query_file)
    folder = tmp_path_factory.mktemp("library")
    index_folder(root, folder)
    return MotionLibrary(folder), query_file


def _query(library, query_file, sensors=None):
    recording = sensors_of(load_motion(query_file))
    if sensors is not None:
        recording = replace(recording, sensors=tuple(t for t in recording.sensors if t.name in sensors))
    return make_query(recording, str(query_file), library.rate)


def test_excerpts_are_the_io_layers_and_the_squat_is_found_inside_the_long_take(library):
    lib, query_file = library
    collection = lib.features("ghat")
    query = _query(lib, query_file)
    hits, _stats = rx.excerpts_of_query(query, collection, k=4)
    expected, _ = search_excerpts(collection, query.sequences["ghat"], 4)
    assert [(h.record.path, h.excerpt) for h in hits] == [(h.record.path, h.excerpt) for h in expected]
    best = hits[0]
    assert best.record.name == "long_take.c3d" and 4.5 <= best.start_s < best.end_s <= 10.5


def test_a_subset_query_searches_the_columns_it_has(library):
    lib, query_file = library
    collection = lib.features("ghat")
    lower = ("hip", "left_lower_leg", "right_lower_leg")
    query = _query(lib, query_file, lower)
    assert query.sensors == lower
    hits, _stats = rx.excerpts_of_query(query, collection, k=3)
    columns = sensor_columns("ghat", lower)
    expected, _ = find_excerpts(query.sequences["ghat"].astype(float), [s[:, columns] for s in collection.sequences], 3)
    assert [h.excerpt for h in hits] == expected


def test_an_excerpt_pair_follows_the_path_inside_the_excerpt_from_its_start(library):
    lib, query_file = library
    collection = lib.features("ghat")
    query = _query(lib, query_file)
    hit = next(h for h in rx.excerpts_of_query(query, collection, k=4)[0] if h.record.name == "long_take.c3d")
    sequence = collection.sequences[hit.excerpt.document]
    pair = rx.prepare_excerpt_pair(query, None, query.name, hit, sequence, "ghat", lib.rate)
    path = pair.alignment.path
    n, length = len(query.sequences["ghat"]), hit.excerpt.end - hit.excerpt.start + 1
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, length - 1)
    assert pair.alignment.cost.shape == (n, length)
    # the DTW of the query against the excerpt's frames is the subsequence match's cost
    assert pair.alignment.distance == pytest.approx(hit.cost, rel=1e-6)
    rate = pair.match_document.rate
    assert pair.match_start == round(hit.start_s * rate) > 0
    frames = np.array([pair.frames_at(step) for step in range(pair.steps)])
    assert frames[0, 1] == pair.match_start and frames[-1, 1] <= round(hit.end_s * rate)
    assert np.all(np.diff(frames[:, 1]) >= 0) and np.all(np.diff(frames[:, 0]) >= 0)
    assert frames[-1, 0] == min(round((n - 1) * pair.query_document.rate / lib.rate),
                                pair.query_document.n_frames - 1)
    assert "excerpt" in pair.match_label and f"{hit.start_s:.2f}" in pair.match_label


def test_a_query_without_the_feature_set_is_one_line_naming_it(library):
    lib, query_file = library
    query = replace(_query(lib, query_file), sequences={}, skipped={"ghat": "too short"})
    with pytest.raises(Exception, match="squat_query.c3d.*no ghat features"):
        rx.excerpts_of_query(query, lib.features("ghat"))
