"""``xmodal query`` and the window's search service give the same hits and accept the same combinations.

The command line runs through ``main(argv)`` (what ``xmodal query`` runs); the
window's side is what the retrieval panel hands its worker: the open document's
:class:`~app.state.retrieval.query.QueryDescription` and
:func:`app.state.retrieval.service.search`.  Same documents, same order, the
same costs bit for bit, the same excerpt frames; the same refusals, with the
same reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.core.demo import generate_clip, generate_sequence
from app.io.c3d.file import write_c3d
from app.io.errors import MotionFileError
from app.io.library import MotionLibrary
from app.main import main
from app.state.document import load_document
from app.state.retrieval import service
from app.state.retrieval.excerpts import EXCERPTS_K
from app.state.retrieval.query import QueryDescription
from app.state.retrieval.service import SearchOptions

LOWER_BODY = ("hip", "left_lower_leg", "right_lower_leg")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    root = tmp_path_factory.mktemp("service") / "takes"
    for number, motion_class in enumerate(("squat", "jumping_jack", "rotate_arms", "squat", "jumping_jack")):
        (root / motion_class).mkdir(parents=True, exist_ok=True)
        write_c3d(generate_clip(motion_class, seed=number, duration=4.0).markers,
                  root / motion_class / f"{motion_class}_{number}.c3d")
    (root / "long").mkdir()
    write_c3d(generate_sequence(("jumping_jack", "squat", "rotate_arms"), seconds=5.0, seed=7).markers,
              root / "long" / "long_take.c3d")
    query_file = root.parent / "squat_query.c3d"  # not in the library
    write_c3d(generate_clip("squat", seed=11, duration=4.0).markers, query_file)
    lib = root.parent / "lib"
    assert main(["index", str(root), "--out", str(lib), "--quiet"]) == 0
    return lib, query_file


def _command_line(argv, monkeypatch, capsys):
    """Run ``xmodal query`` with ``argv``; what the search service gave it, and its printed lines."""
    found = []
    real = service.search

    def spy(*args, **kwargs):
        found.append(real(*args, **kwargs))
        return found[-1]
    monkeypatch.setattr(service, "search", spy)
    assert main(["query", *argv]) == 0
    assert len(found) == 1, "the command made one service call"
    return found[0], capsys.readouterr().out.splitlines()


def _window(lib, query_file, options, sensors=None):
    """The retrieval panel's search: the open document described as the panel does, and the service."""
    opened = MotionLibrary(lib)
    description = QueryDescription("document", str(query_file), sensors=sensors, data=load_document(query_file))
    return service.search(description, opened.features("ghat"), options, opened.rate)


@pytest.mark.parametrize("sensors", [None, LOWER_BODY], ids=["five", "lower-body"])
def test_a_ranking_is_the_same_from_the_command_line_and_the_window(library, monkeypatch, capsys, sensors):
    lib, query_file = library
    argv = [str(query_file), "--library", str(lib), "--set", "ghat", "-k", "6"]
    cli, lines = _command_line(argv + (["--sensors", *sensors] if sensors else []), monkeypatch, capsys)
    window = _window(lib, query_file, SearchOptions("documents"), sensors)
    assert cli.query.sensors == window.query.sensors == (sensors or cli.query.sensors)
    for fs, sequence in cli.query.sequences.items():
        assert np.array_equal(sequence, window.query.sequences[fs]), "the same query features, bit for bit"
    k = len(cli.ranking.indices)
    assert k == 6 and len(window.ranking.indices) == len(MotionLibrary(lib).features("ghat"))
    assert cli.ranking.indices.tolist() == window.ranking.indices[:k].tolist()
    assert cli.ranking.distances.tobytes() == window.ranking.distances[:k].tobytes()
    records = MotionLibrary(lib).features("ghat").records
    printed = [line.split()[-1] for line in lines[2:2 + k]]
    assert printed == [str(records[i].path) for i in window.ranking.indices[:k]]


@pytest.mark.parametrize("sensors", [None, LOWER_BODY], ids=["five", "lower-body"])
def test_an_excerpt_search_is_the_same_from_the_command_line_and_the_window(library, monkeypatch, capsys, sensors):
    lib, query_file = library
    argv = [str(query_file), "--library", str(lib), "--set", "ghat", "-k", str(EXCERPTS_K), "--excerpts"]
    cli, lines = _command_line(argv + (["--sensors", *sensors] if sensors else []), monkeypatch, capsys)
    window = _window(lib, query_file, SearchOptions("excerpts", EXCERPTS_K), sensors)
    assert cli.hits and [(h.record.path, h.excerpt) for h in cli.hits] == \
        [(h.record.path, h.excerpt) for h in window.hits]
    assert np.array([h.cost for h in cli.hits]).tobytes() == np.array([h.cost for h in window.hits]).tobytes()
    inside = next(h for h in window.hits if h.record.name == "long_take.c3d")
    assert 4.5 <= inside.start_s < inside.end_s <= 10.5  # the squat inside the long take
    # a squat first: a squat clip, or (per query frame, the lower body) the squat inside the long take
    assert window.hits[0].record.name.startswith("squat_") or window.hits[0] == inside
    printed = [line.split() for line in lines[2:2 + len(window.hits)]]
    assert [(row[2], row[3], row[-1]) for row in printed] == \
        [(f"{h.start_s:.2f}", f"{h.end_s:.2f}", str(h.record.path)) for h in window.hits]


def test_a_subset_compares_fewer_columns_than_all_five(library, monkeypatch, capsys):
    """The subset really is searched on its columns (a test that could not tell the two apart would pass)."""
    lib, query_file = library
    five = _window(lib, query_file, SearchOptions("excerpts", 3))
    lower = _window(lib, query_file, SearchOptions("excerpts", 3), LOWER_BODY)
    assert lower.query.sequences["ghat"].shape[1] == 2 * len(LOWER_BODY) < five.query.sequences["ghat"].shape[1]
    assert [h.cost for h in lower.hits] != [h.cost for h in five.hits]


COMBINATIONS = [  # (command-line arguments; the same as options and sensors for the window; searched?)
    ([], SearchOptions("documents", 3), None, True),
    (["--sensors", *LOWER_BODY], SearchOptions("documents", 3), LOWER_BODY, True),
    (["--excerpts", "--sensors", *LOWER_BODY], SearchOptions("excerpts", 3), LOWER_BODY, True),
    (["--feedback", "1"], SearchOptions("documents", 3, feedback=1), None, True),
    (["--feedback", "1", "--excerpts"], SearchOptions("excerpts", 3, feedback=1), None, False),
    (["--feedback", "1", "--excerpts", "--sensors", "hip"], SearchOptions("excerpts", 3, feedback=1), ("hip",),
     False),
    (["--feedback", "-1"], SearchOptions("documents", 3, feedback=-1), None, False),
    # resident shards hold all five sensors and rank on the workers: a subset or feedback is refused, before
    # any cluster is reached
    (["--scheduler", "tcp://nowhere:1", "--sensors", "hip"], SearchOptions("documents", 3, scheduler="tcp://nowhere:1"),
     ("hip",), False),
    (["--distributed", "--feedback", "1"], SearchOptions("documents", 3, distributed=True, feedback=1), None, False),
]


@pytest.mark.parametrize("extra, options, sensors, searched", COMBINATIONS,
                         ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_the_command_line_and_the_window_accept_and_refuse_the_same_combinations(library, capsys, extra, options,
                                                                                 sensors, searched):
    lib, query_file = library
    code = main(["query", str(query_file), "--library", str(lib), "--set", "ghat", "-k", "3", *extra])
    err = capsys.readouterr().err.strip()
    try:
        _window(lib, query_file, options, sensors)
    except MotionFileError as exc:
        window_reason = exc.problem
    else:
        window_reason = None
    assert (code == 0) == (window_reason is None) == searched
    if not searched:  # one line, the same reason (each names its own file first)
        assert code == 2 and len(err.splitlines()) == 1 and err.endswith(": " + window_reason)


def test_the_library_services_take_progress_and_stop_as_plain_callables(library, tmp_path):
    """No worker object: opening reports each feature set before it prepares it (0/3 ..) and the end (3/3),
    so a long first set is not a silent wait; a stop asked for before the first file
    keeps an empty index (what was indexed so far), and the evaluation stops before its first set."""
    from app.state.retrieval.evaluation import evaluate_actors
    from app.state.retrieval.search import build_library, open_library

    lib, _query_file = library
    steps = []
    opened = open_library(lib, lambda done, total, message: steps.append((done, total)))
    total = steps[0][1]
    assert steps[0] == (0, total) and steps[-1] == (total, total) and steps == sorted(steps)
    assert {done for done, _ in steps} == set(range(total + 1)) and opened.collections
    built = build_library(lib.parent / "takes", tmp_path / "stopped", should_stop=lambda: True)
    assert not built.collections and not built.library.documents
    assert evaluate_actors(opened.collections, ["x"], should_stop=lambda: True).evaluations == {}


@pytest.mark.parametrize("sensors", [None, LOWER_BODY], ids=["five", "lower-body"])
def test_a_sharded_excerpt_search_finds_the_local_hits_on_the_same_columns(library, sensors):
    """--distributed/--scheduler with or without --sensors: the shards scan the same columns as one process."""
    distributed = pytest.importorskip("distributed")
    from app.state.retrieval.excerpts import excerpts_of_query

    lib, query_file = library
    local = _window(lib, query_file, SearchOptions("excerpts", 5), sensors)
    collection = MotionLibrary(lib).features("ghat")
    # in-process workers (no process start-up); the dashboard on any free port (another cluster may hold 8787)
    with distributed.LocalCluster(n_workers=2, processes=False, dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        sharded, stats = excerpts_of_query(local.query, collection, 5, client)
    assert stats is None and [(h.record.path, h.excerpt) for h in sharded] == \
        [(h.record.path, h.excerpt) for h in local.hits]
