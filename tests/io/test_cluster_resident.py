"""Resident shards on a real dask cluster: a `dask scheduler` and two `dask worker` processes on 127.0.0.1.

The hits are the single-process hits and the brute force's; a second query sends no document data (the
bytes the scheduler and the workers write, from /proc, stay below the library's features, while the old
path that ships the documents is measured above them); a worker killed with a query waiting on it leaves
the query to the survivor, which reloads the shard; with no worker left the query fails with one line.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

pytest.importorskip("distributed")

from app.core.dtw.excerpt.rule import ExcerptRule  # noqa: E402
from app.core.dtw.excerpt.search import brute_force_excerpts, find_excerpts  # noqa: E402
from app.core.retrieval.ranking import rank  # noqa: E402
from app.io.cluster.shards import ResidentLibrary, ShardError, ShardsCancelled  # noqa: E402
from app.io.library import MotionLibrary  # noqa: E402

from dask_cluster import WAIT_S, connected, real_cluster  # noqa: E402  (tests/dask_cluster.py)


def _queries(collection, rng):
    docs = collection.sequences
    return [np.asarray(docs[i][a:a + 50], dtype=np.float64) + rng.normal(scale=0.02, size=(50, docs[i].shape[1]))
            for i, a in ((1, 30), (len(docs) - 2, 100))]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with real_cluster(tmp_path_factory.mktemp("dask")) as (address, processes), connected(address, 2) as client:
        yield client, processes


def test_excerpts_and_ranking_on_a_real_scheduler_are_the_single_process_hits(cluster, class_clip_library):
    client, _ = cluster
    collection = MotionLibrary(class_clip_library).features("a")
    # the shards exchange their seeds and picks after every document
    service = ResidentLibrary(client, class_clip_library, "a")
    assert len(service.specs) == 2 and len(set(service.placement)) == 2
    rng = np.random.default_rng(3)
    for query in _queries(collection, rng):
        for k in (1, 5):
            want = brute_force_excerpts(query, collection.sequences, k)
            assert want == find_excerpts(query, collection.excerpt_documents, k)[0]
            assert service.excerpts(query, k) == want
            assert service.excerpts(query, k, share_tau=False) == want
        rule = ExcerptRule(2, "accumulated")  # the other tempo range and cost travel with the query
        assert service.excerpts(query, 5, rule=rule) == brute_force_excerpts(query, collection.sequences, 5, rule)
        alone = rank(query, collection.dtw_library, 4)
        spread = service.rank(query, 4)
        assert spread.indices.tolist() == alone.indices.tolist()
        np.testing.assert_array_equal(spread.distances, alone.distances)
    assert {p["worker"] for p in service.last} == set(service.placement)  # each shard ran where it lives
    assert all(p["resident"] for p in service.last)


def _received(processes) -> int:
    """Bytes the scheduler's and the workers' open TCP connections have received (``ss -tinp``: the
    kernel's count per socket, whatever the sender -- this test's client or another cluster process)."""
    import re

    pids = {p.pid for p in [processes["scheduler"]] + processes["workers"]}
    out = subprocess.run(["ss", "-tinpH"], capture_output=True, text=True, timeout=WAIT_S).stdout
    total, owned = 0, False
    for line in out.splitlines():
        if "users:(" in line:
            owned = bool({int(x) for x in re.findall(r"pid=(\d+)", line)} & pids)
        elif owned:
            found = re.search(r"bytes_received:(\d+)", line)
            total += int(found.group(1)) if found else 0
            owned = False
    return total


def test_a_second_query_sends_no_document_data(cluster, class_clip_library):
    client, processes = cluster
    if shutil.which("ss") is None:
        pytest.skip("no ss (iproute2) here to count the bytes received")
    from app.io.cluster.excerpts import distributed_excerpts
    from app.io.library.store import feature_file

    library = MotionLibrary(class_clip_library)
    collection = library.features("a")
    features = feature_file(class_clip_library, "a", library.generation).stat().st_size
    query = _queries(collection, np.random.default_rng(5))[0]
    service = ResidentLibrary(client, class_clip_library, "a")
    first = service.excerpts(query, 5)  # opens the shards (if an earlier test did not)
    before = _received(processes)
    assert service.excerpts(query, 5) == first
    resident = _received(processes) - before
    assert service.payload_bytes < features / 10
    assert resident < features, f"{resident} bytes received for a query, the features are {features}"
    before = _received(processes)
    assert distributed_excerpts(client, query, collection.sequences, 5) == first  # the path that ships them
    assert _received(processes) - before > features  # the measurement sees documents when they travel


def _wait_until(condition, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.05)


def _processing(client) -> int:
    return sum(len(tasks) for tasks in client.processing().values())


@pytest.mark.parametrize("mode", ["excerpts", "ranking"])
def test_a_cancelled_query_leaves_no_task_behind_and_the_next_query_answers(cluster, class_clip_library, mode):
    """A query waiting on busy workers is cancelled: its tasks leave the scheduler, nothing is merged, the
    shards answered so far were reported, and the next query gives the single-process hits."""
    import threading

    from distributed import Event, wait

    client, _ = cluster
    collection = MotionLibrary(class_clip_library).features("a")
    query = _queries(collection, np.random.default_rng(11))[0]
    service = ResidentLibrary(client, class_clip_library, "a")
    service.load(("excerpts", "ranking"))

    def ask(**hooks):
        return service.excerpts(query, 5, **hooks) if mode == "excerpts" else service.rank(query, 4, **hooks)
    want = ask()
    gate = Event(f"xmodal-test-gate-{mode}", client=client)  # every worker's one thread waits on it
    blockers = [client.submit(gate.wait, 3 * WAIT_S, workers=[w], pure=False) for w in service.placement]
    _wait_until(lambda: _processing(client) == 2, "the blocking tasks to start")
    stop, steps, outcome = threading.Event(), [], {}

    def run():
        try:
            outcome["answer"] = ask(progress=lambda done, total: steps.append((done, total)), should_stop=stop.is_set)
        except ShardsCancelled as exc:
            outcome["error"] = str(exc)
    thread = threading.Thread(target=run)
    thread.start()
    _wait_until(lambda: _processing(client) == 4, "the shard tasks to wait behind the blockers")
    stop.set()
    thread.join(WAIT_S)
    assert not thread.is_alive() and "answer" not in outcome
    assert "cancelled" in outcome["error"] and "\n" not in outcome["error"]
    assert steps == [(0, 2)]
    _wait_until(lambda: _processing(client) == 2, "the cancelled shard tasks to leave the scheduler")
    gate.set()
    wait(blockers, timeout=WAIT_S)
    gate.clear()
    again = ask()
    if mode == "excerpts":
        assert again == want
    else:
        assert again.indices.tolist() == want.indices.tolist() and again.distances.tolist() == want.distances.tolist()


def test_an_excerpt_shard_stops_at_its_stop_event(cluster, class_clip_library):
    from distributed import Event

    from app.io.cluster.resident import search_excerpts_shard

    client, _ = cluster
    collection = MotionLibrary(class_clip_library).features("a")
    query = _queries(collection, np.random.default_rng(13))[0]
    spec = ResidentLibrary(client, class_clip_library, "a").specs[0]
    Event("xmodal-test-stopped", client=client).set()
    rule = ExcerptRule()
    stopped = client.submit(search_excerpts_shard, spec, query, 5, None, 0, 1, rule, "", "xmodal-test-stopped",
                            pure=False).result()
    running = client.submit(search_excerpts_shard, spec, query, 5, None, 0, 1, rule, "", "xmodal-test-not-set",
                            pure=False).result()
    Event("xmodal-test-stopped", client=client).clear()
    assert stopped["stopped"] and stopped["hits"] == [] and stopped["cells"] == 0
    assert not running["stopped"] and len(running["hits"]) == 5 and running["cells"] > 0


def test_a_worker_killed_under_a_query_leaves_it_to_the_survivor(tmp_path, class_clip_library):
    import threading

    collection = MotionLibrary(class_clip_library).features("a")
    query = _queries(collection, np.random.default_rng(7))[1]
    want = brute_force_excerpts(query, collection.sequences, 5)
    no_stealing = {"DASK_DISTRIBUTED__SCHEDULER__WORK_STEALING": "False"}  # the shard task waits on its worker
    with real_cluster(tmp_path, env=no_stealing) as (address, processes), connected(address, 2) as client:
        service = ResidentLibrary(client, class_clip_library, "a", no_worker_grace_s=2.0)
        service.load()
        victim = service.placement[0]
        pids = client.run(os.getpid)
        # the worker's one thread is busy, so the query's shard task waits on it when the worker dies
        blocker = client.submit(time.sleep, 3 * WAIT_S, workers=[victim], pure=False)
        _wait_until(lambda: len(client.processing().get(victim, ())) == 1, "the blocking task to start")
        answer = {}
        thread = threading.Thread(target=lambda: answer.update(hits=service.excerpts(query, 5)))
        thread.start()
        _wait_until(lambda: len(client.processing().get(victim, ())) == 2, "the shard task to wait on its worker")
        os.kill(pids[victim], signal.SIGKILL)
        thread.join(WAIT_S)
        assert not thread.is_alive()
        assert answer["hits"] == want
        survivor = next(w for w in pids if w != victim)
        assert [p["worker"] for p in service.last] == [survivor, survivor]
        assert service.last[0]["resident"] is False  # reloaded on the survivor from the library folder
        assert service.placement == [survivor, survivor]
        del blocker
        os.kill(pids[survivor], signal.SIGKILL)
        with pytest.raises(ShardError) as caught:
            service.excerpts(query, 5)
        message = str(caught.value)
        assert "\n" not in message and ("no partial result" in message or "no dask worker" in message)



def test_the_query_command_searches_the_resident_shards(cluster, class_clip_library, tmp_path, capsys):
    from app.core.demo import generate_clip
    from app.io.c3d.file import write_c3d
    from app.main import main

    client, _ = cluster
    address = client.scheduler.address
    query = tmp_path / "squat.c3d"
    write_c3d(generate_clip("squat", seed=77, duration=4.0).markers, query)
    outputs = []
    for extra in ([], ["--scheduler", address]):
        for mode in (["--excerpts"], []):
            assert main(["query", str(query), "--library", str(class_clip_library), "--set", "a", "-k", "3",
                         *mode, *extra]) == 0
            out = capsys.readouterr().out.splitlines()
            outputs.append([line for line in out if line[:4].strip().isdigit()])  # the hit lines, not timings
            assert ("resident shards" in out[-1]) == bool(extra)
    assert outputs[0] == outputs[2] and outputs[1] == outputs[3] and len(outputs[0]) == 3


def test_a_reindexed_library_replaces_the_resident_shard(tmp_path):
    from app.core.demo import generate_clip
    from app.io.c3d.file import write_c3d
    from app.io.cluster.resident import ShardSpec, ShardStale, resident_shard
    from app.io.library import index_folder

    (tmp_path / "db").mkdir()
    for seed, motion in enumerate(("squat", "walk", "punch")):
        write_c3d(generate_clip(motion, seed=seed, duration=4.0).markers, tmp_path / "db" / f"{motion}.c3d")
        if seed == 1:
            index_folder(tmp_path / "db", tmp_path / "lib")
            old = MotionLibrary(tmp_path / "lib")
    folder = str((tmp_path / "lib").resolve())
    spec = ShardSpec(folder, old.generation, "a", 0, 1)
    shard, resident = resident_shard(spec)
    assert not resident and resident_shard(spec) == (shard, True)
    index_folder(tmp_path / "db", tmp_path / "lib")  # the third clip: a new generation
    new = MotionLibrary(tmp_path / "lib")
    assert new.generation != old.generation
    fresh, resident = resident_shard(ShardSpec(folder, new.generation, "a", 0, 1))
    assert not resident and len(fresh.sequences) == 3
    with pytest.raises(ShardStale, match="re-indexed"):
        resident_shard(spec)  # the old generation is gone from the cache and from the folder
