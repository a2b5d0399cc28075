"""Queries with fewer sensors than the library (a lower-body setup, real units levelled), ranked on the
columns both have: the same distances the reference DP gives on those columns."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.core.demo import generate_clip
from app.core.dtw.pair.reference import dtw_cost
from app.core.placements import PAPER_SENSORS
from app.io.c3d.file import write_c3d
from app.io.errors import MotionFileError
from app.io.library import MotionLibrary, index_folder
from app.io.loader import load_motion, sensors_of
from app.state.retrieval import search as rs
from app.state.retrieval.query import make_query
from app.state.retrieval.sensors import document_columns

LOWER_BODY = ("hip", "left_lower_leg", "right_lower_leg")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    root = tmp_path_factory.mktemp("clips")
    for number, (motion_class, actor) in enumerate([(c, a) for c in ("squat", "jumping_jack", "rotate_arms")
                                                    for a in ("bd", "tr")], start=1):
        (root / motion_class).mkdir(exist_ok=True)  # HDM05-style names: class folder, actor in the name
        write_c3d(generate_clip(motion_class, seed=number, duration=4.0).markers,
                  root / motion_class / f"HDM_{actor}_{motion_class}_{number:03d}_120.c3d")
    folder = tmp_path_factory.mktemp("library")
    index_folder(root, folder)
    lib = MotionLibrary(folder)
    return root, lib


def _lower_body(recording):
    return replace(recording, sensors=tuple(t for t in recording.sensors if t.name in LOWER_BODY))


def test_a_lower_body_query_ranks_on_the_columns_both_have(library):
    root, lib = library
    query_file = sorted((root / "squat").glob("*.c3d"))[0]
    recording = _lower_body(sensors_of(load_motion(query_file)))
    query = make_query(recording, str(query_file), lib.rate)
    assert query.sensors == LOWER_BODY and not query.all_sensors
    assert "hip, left_lower_leg, right_lower_leg only" in query.describe()
    collection = lib.features("ghat")
    assert query.sequences["ghat"].shape[1] == 2 * len(LOWER_BODY)  # θ and φ per sensor
    ranking = rs.rank_query(query, collection)
    columns = document_columns(query.sensors, "ghat", collection.sequences[0])
    assert columns.shape[1] == query.sequences["ghat"].shape[1]
    expected = [dtw_cost(query.sequences["ghat"].astype(float),
                              document_columns(query.sensors, "ghat", doc).astype(float)) for doc in collection.sequences]
    assert np.allclose(ranking.distances, np.sort(expected), rtol=1e-4)
    assert str(collection.records[ranking.indices[0]].path).endswith(query_file.name)  # itself, on three sensors
    # the whole query (five sensors) ranks on every column and differs
    whole = rs.rank_query(make_query(sensors_of(load_motion(query_file)), str(query_file), lib.rate),
                          collection)
    assert not np.allclose(np.sort(whole.distances)[1:], np.sort(expected)[1:])


def test_classes_among_the_best_counts_each_class_most_first(library):
    _root, lib = library
    collection = lib.features("ghat")
    labels = [r.label for r in collection.records]
    text = rs.classes_among(collection.records, range(len(labels)))
    assert text.startswith(f"classes among the {len(labels)} best: ")
    for label in set(labels):
        assert f"{label} {labels.count(label)}" in text


def test_a_recording_without_any_of_the_five_places_says_so(library):
    root, lib = library
    recording = sensors_of(load_motion(sorted((root / "squat").glob("*.c3d"))[0]))
    renamed = replace(recording, sensors=tuple(replace(t, name=f"00B4{k:04X}") for k, t in
                                               enumerate(recording.sensors)))
    with pytest.raises(MotionFileError, match="none of the body places .* device mapping"):
        make_query(renamed, "units", lib.rate)


@pytest.mark.data
def test_the_neura_walk_queries_with_hip_and_shanks_levelled(library, shared_data):
    from app.experiments.neura_walk import real_units, walk_folder
    _root, lib = library
    units = real_units(walk_folder(shared_data))
    query = make_query(units, "neura walk", lib.rate, level=True)
    assert query.sensors == LOWER_BODY  # the walk has no forearm units
    assert set(query.levelled) >= set(LOWER_BODY) and all(0 <= a <= 180 for a in query.levelled.values())
    assert "levelled" in query.describe()
    ranking = rs.rank_query(query, lib.features("ghat"))
    assert len(ranking.indices) == len(lib.features("ghat")) and np.all(np.isfinite(ranking.distances))
    assert set(PAPER_SENSORS) - set(query.sensors) == {"left_lower_arm", "right_lower_arm"}


def test_the_places_asked_for_are_compared_in_library_order_and_a_missing_one_is_named(library):
    root, lib = library
    recording = _lower_body(sensors_of(load_motion(sorted((root / "squat").glob("*.c3d"))[0])))
    query = make_query(recording, "units", lib.rate, sensors=("right_lower_leg", "hip"))
    assert query.sensors == ("hip", "right_lower_leg") and query.sequences["ghat"].shape[1] == 4
    with pytest.raises(MotionFileError, match="units: has no sensor left_lower_arm"):
        make_query(recording, "units", lib.rate, sensors=("hip", "left_lower_arm"))
    with pytest.raises(MotionFileError, match="compares no sensor"):
        make_query(recording, "units", lib.rate, sensors=())
