"""Where the window searches (:mod:`app.state.retrieval.cluster`): the choice, its settings line and options,
and the connection kept between searches, through the search service the command line calls."""

from __future__ import annotations

import socket

import pytest

from app.io.errors import MotionFileError
from app.io.library import MotionLibrary
from app.state.retrieval import service
from app.state.retrieval.cluster import ClusterChoice, ClusterConnection
from app.state.retrieval.query import QueryDescription
from app.state.retrieval.service import SearchOptions


def free_port() -> int:
    """A port nothing listens on (bound and released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("choice", [ClusterChoice(), ClusterChoice("localcluster", 3),
                                    ClusterChoice("scheduler", address="tcp://10.0.0.5:8786")])
def test_a_choice_is_read_back_from_its_settings_line(choice):
    assert ClusterChoice.parse(choice.text()) == choice and choice.problem() is None


@pytest.mark.parametrize("text", ["", "nonsense", "localcluster:x", "localcluster:0", "tcp://", "tcp://host",
                                  "tcp://host:80/x", None])
def test_an_unreadable_setting_is_one_process(text):
    assert ClusterChoice.parse(text) == ClusterChoice()


def test_a_bad_choice_says_why_in_one_line():
    for choice, words in ((ClusterChoice("scheduler", address="host:8786"), "tcp://host:port"),
                          (ClusterChoice("localcluster", 0), "1 to 64"), (ClusterChoice("grid"), "unknown")):
        assert words in choice.problem() and "\n" not in choice.problem()


def test_the_options_are_the_command_lines():
    base = SearchOptions("excerpts", 5)
    assert ClusterChoice("localcluster", 2).options(base) == SearchOptions("excerpts", 5, distributed=True, workers=2)
    assert ClusterChoice("scheduler", address="tcp://h:1").options(base) == \
        SearchOptions("excerpts", 5, scheduler="tcp://h:1")
    assert ClusterChoice().options(SearchOptions("excerpts", 5, scheduler="tcp://h:1")) == base


@pytest.fixture(scope="module")
def local_cluster():
    pytest.importorskip("distributed")
    connection = ClusterConnection(ClusterChoice("localcluster", 2))
    yield connection
    connection.close()


def _description(class_clip_library, tmp_path):
    from app.core.demo import generate_clip
    from app.io.c3d.file import write_c3d

    query = tmp_path / "squat.c3d"
    write_c3d(generate_clip("squat", seed=77, duration=4.0).markers, query)
    return QueryDescription("file", str(query))


def test_a_kept_connection_searches_as_one_process(local_cluster, class_clip_library, tmp_path):
    library = MotionLibrary(class_clip_library)
    collection = library.features("a")
    description = _description(class_clip_library, tmp_path)
    for options in (SearchOptions("documents", 4), SearchOptions("excerpts", 5)):
        local = service.search(description, collection, options, library.rate)
        said = []
        for _ in range(2):  # the second search finds the shards resident: nothing connected or loaded again
            steps = []
            said.append(steps)
            sharded = service.search(description, collection, local_cluster.choice.options(options), library.rate,
                                     cluster=local_cluster, progress=lambda d, t, m: steps.append((d, t, m)))
            assert sharded.options.sharded
            if options.mode == "documents":
                assert sharded.ranking.indices.tolist() == local.ranking.indices.tolist()
                assert sharded.ranking.distances.tolist() == local.ranking.distances.tolist()
            else:
                assert [(h.record.path, h.excerpt) for h in sharded.hits] == \
                    [(h.record.path, h.excerpt) for h in local.hits]
            assert steps[-1] == (2, 2, "2/2 shards answered on a LocalCluster of 2 workers")
        assert any(m.startswith("loading shards on a LocalCluster of 2 workers: 2/2") for _d, _t, m in said[0])
        assert not [m for _d, _t, m in said[1] if "loading" in m or "connecting" in m]


def test_an_unreachable_scheduler_is_one_line_and_the_connection_tries_again(class_clip_library, tmp_path):
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{free_port()}"
    connection = ClusterConnection(ClusterChoice("scheduler", address=address))
    library = MotionLibrary(class_clip_library)
    description = _description(class_clip_library, tmp_path)
    options = connection.choice.options(SearchOptions("documents", 3))
    for _ in range(2):
        with pytest.raises(MotionFileError) as caught:
            service.search(description, library.features("a"), options, library.rate, cluster=connection)
        assert address in str(caught.value) and "\n" not in str(caught.value)
        assert not connection.connected
