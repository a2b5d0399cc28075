"""The window searches on a cluster (Retrieval ▸ Search on a cluster…): a LocalCluster of two workers and a real
`dask scheduler` with two `dask worker` processes give the hits of one process; progress while the shards
answer; Cancel stops the cluster's tasks and the next search works; an unreachable scheduler is one line and
the window stays usable; the choice is remembered."""

from __future__ import annotations

import socket

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialogButtonBox

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d
from app.state.retrieval.cluster import ClusterChoice

pytestmark = pytest.mark.gui
distributed = pytest.importorskip("distributed")

WAIT_MS = 180_000  # a busy machine starts worker processes slowly; never unbounded


@pytest.fixture(scope="module", autouse=True)
def _dask_offload_thread():
    """distributed's offload thread lives as long as the process once it is used: started before the
    tests' snapshot of the running threads, it is not a thread a test left running."""
    from distributed.utils import _offload_executor

    _offload_executor.submit(lambda: None).result()


@pytest.fixture(scope="module")
def query_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cluster_query") / "squat_query.c3d"
    write_c3d(generate_clip("squat", seed=77, duration=4.0).markers, path)
    return path


@pytest.fixture(scope="module")
def real_scheduler(tmp_path_factory):
    from dask_cluster import WAIT_S, connected, real_cluster

    with real_cluster(tmp_path_factory.mktemp("dask")) as (address, _processes), connected(address, 2) as client:
        yield address, client, WAIT_S


def _panel(qtbot, window, library, query, wait_opened):
    window.workspaces.switch("retrieve")
    panel = window.panels["retrieval"]
    with qtbot.waitSignal(panel.libraryChanged, timeout=WAIT_MS):
        panel.open_library(library)
    window.files.open(query)
    wait_opened(window)
    return panel


def _found(qtbot, panel, mode: str):
    """Search in ``mode``; what the window shows: the ranked table's rows, or the excerpts' (path, excerpt)."""
    panel.set_mode(mode)
    with qtbot.waitSignal(panel.rankingChanged, timeout=WAIT_MS):
        panel.search()
    if mode == "documents":
        table = panel.table
        return [tuple(table.text(row, column) for column in range(5)) for row in range(table.row_count())]
    return [(h.record.path, h.excerpt) for h in panel.state.excerpts.hits]


def _choose(qtbot, panel, choice: ClusterChoice):
    box = panel.cluster_box
    box.set_choice(choice)
    qtbot.waitUntil(lambda: box.connection is not None and box.connection.connected
                    and not box.connect_tasks.busy, timeout=WAIT_MS)


def test_the_window_searches_on_a_local_cluster_with_the_hits_of_one_process(qtbot, window, class_clip_library,
                                                                            query_file, wait_opened):
    panel = _panel(qtbot, window, class_clip_library, query_file, wait_opened)
    local = {mode: _found(qtbot, panel, mode) for mode in ("documents", "excerpts")}
    assert len(local["documents"]) == 12 and len(local["excerpts"]) == 10
    steps = []
    panel.search_tasks.progress.connect(lambda done, total, message: steps.append(message))
    _choose(qtbot, panel, ClusterChoice("localcluster", 2))
    assert "connected to a LocalCluster of 2 workers (2 workers)" in panel.status.text()
    for mode in ("documents", "excerpts"):
        assert _found(qtbot, panel, mode) == local[mode]
        assert steps[-1] == "2/2 shards answered on a LocalCluster of 2 workers"
    assert any(message.startswith("loading shards on a LocalCluster of 2 workers") for message in steps)
    assert panel.cluster_box.progress.isHidden() and panel.cluster_box.cancel_button.isHidden()
    assert "excerpts by subsequence DTW" in panel.status.text()


def _processing(client) -> int:
    return sum(len(tasks) for tasks in client.processing().values())


def test_cancel_stops_the_cluster_search_and_the_next_search_works(qtbot, window, class_clip_library, query_file,
                                                                  wait_opened, real_scheduler):
    address, client, wait_s = real_scheduler
    panel = _panel(qtbot, window, class_clip_library, query_file, wait_opened)
    local = _found(qtbot, panel, "excerpts")
    _choose(qtbot, panel, ClusterChoice("scheduler", address=address))
    assert _found(qtbot, panel, "excerpts") == local  # the shards are resident now
    box = panel.cluster_box
    gate = distributed.Event("xmodal-window-gate", client=client)  # every worker's one thread waits on it
    workers = sorted(client.scheduler_info()["workers"])
    blockers = [client.submit(gate.wait, 3 * wait_s, workers=[w], pure=False) for w in workers]
    qtbot.waitUntil(lambda: _processing(client) == 2, timeout=WAIT_MS)
    panel.search()
    qtbot.waitUntil(lambda: _processing(client) == 4, timeout=WAIT_MS)  # the shard tasks wait behind them
    qtbot.waitUntil(lambda: box.progress.format() == f"0/2 shards answered on {address}", timeout=WAIT_MS)
    assert not box.cancel_button.isHidden()
    qtbot.mouseClick(box.cancel_button, Qt.MouseButton.LeftButton)
    assert panel.status.text() == f"search on {address} cancelled"
    qtbot.waitUntil(lambda: _processing(client) == 2, timeout=WAIT_MS)  # no task of the search is left
    qtbot.waitUntil(lambda: box.cancel_button.isHidden(), timeout=WAIT_MS)
    gate.set()
    distributed.wait(blockers, timeout=wait_s)
    gate.clear()
    assert _found(qtbot, panel, "excerpts") == local
    assert panel.errors == []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_is_one_line_and_the_window_stays_usable(qtbot, window, class_clip_library,
                                                                         query_file, wait_opened):
    panel = _panel(qtbot, window, class_clip_library, query_file, wait_opened)
    address = f"tcp://127.0.0.1:{free_port()}"
    box = panel.cluster_box
    box.set_choice(ClusterChoice("scheduler", address=address))
    qtbot.waitUntil(lambda: "cannot connect" in panel.status.text(), timeout=WAIT_MS)
    line = panel.status.text()
    assert address in line and "\n" not in line and "Traceback" not in line
    qtbot.waitUntil(lambda: box.label.text() == f"{address} (not connected: connects at the next search)",
                    timeout=WAIT_MS)
    qtbot.waitUntil(lambda: box.progress.isHidden(), timeout=WAIT_MS)
    panel.set_mode("documents")
    panel.search()  # tries again, fails again with the same one line
    qtbot.waitUntil(lambda: len(panel.errors) == 1, timeout=WAIT_MS)
    assert address in panel.errors[0] and "\n" not in panel.errors[0]
    box.set_choice(ClusterChoice())
    assert len(_found(qtbot, panel, "documents")) == 12  # one process again: the window still searches


def test_the_choice_is_remembered_next_session(make_window):
    choice = ClusterChoice("scheduler", address="tcp://10.1.2.3:8786")
    first = make_window()
    assert first.panels["retrieval"].cluster_box.choice == ClusterChoice()
    first.panels["retrieval"].cluster_box.set_choice(choice, connect=False)
    first.close()
    second = make_window()
    box = second.panels["retrieval"].cluster_box
    assert box.choice == choice and box.connection is not None and not box.connection.connected
    assert box.label.text() == "tcp://10.1.2.3:8786 (not connected: connects at the next search)"
    box.set_choice(ClusterChoice("localcluster", 3), connect=False)
    second.close()
    assert make_window().panels["retrieval"].cluster_box.choice == ClusterChoice("localcluster", 3)


def test_the_dialog_offers_only_usable_choices(qtbot):
    from app.ui.retrieval.cluster_dialog import ClusterDialog

    dialog = ClusterDialog(ClusterChoice("localcluster", 4))
    qtbot.addWidget(dialog)
    ok = dialog.box.button(QDialogButtonBox.StandardButton.Ok)
    assert dialog.choice() == ClusterChoice("localcluster", 4) and ok.isEnabled()
    dialog.buttons["scheduler"].setChecked(True)
    dialog.address.setText("myhost:8786")
    assert not ok.isEnabled() and "tcp://host:port" in dialog.problem.text()
    dialog.address.setText("tcp://myhost:8786")
    assert ok.isEnabled() and dialog.choice() == ClusterChoice("scheduler", address="tcp://myhost:8786")


def test_a_worker_killed_mid_search_gives_the_reloaded_answer_then_one_line(qtbot, window, class_clip_library,
                                                                           query_file, wait_opened, tmp_path):
    import os
    import signal

    from dask_cluster import WAIT_S, connected, real_cluster

    panel = _panel(qtbot, window, class_clip_library, query_file, wait_opened)
    local = _found(qtbot, panel, "excerpts")
    no_stealing = {"DASK_DISTRIBUTED__SCHEDULER__WORK_STEALING": "False"}  # the shard task waits on its worker
    with real_cluster(tmp_path, env=no_stealing) as (address, _processes), connected(address, 2) as client:
        _choose(qtbot, panel, ClusterChoice("scheduler", address=address))
        assert _found(qtbot, panel, "excerpts") == local
        pids = client.run(os.getpid)
        victim, survivor = sorted(pids)
        gate = distributed.Event("xmodal-window-victim", client=client)
        blocker = client.submit(gate.wait, 3 * WAIT_S, workers=[victim], pure=False)
        qtbot.waitUntil(lambda: len(client.processing().get(victim, ())) == 1, timeout=WAIT_MS)
        with qtbot.waitSignal(panel.rankingChanged, timeout=WAIT_MS):
            panel.search()
            qtbot.waitUntil(lambda: len(client.processing().get(victim, ())) == 2, timeout=WAIT_MS)
            os.kill(pids[victim], signal.SIGKILL)
        assert [(h.record.path, h.excerpt) for h in panel.state.excerpts.hits] == local  # reloaded on the survivor
        del blocker
        os.kill(pids[survivor], signal.SIGKILL)
        panel.search()
        qtbot.waitUntil(lambda: len(panel.errors) == 1, timeout=WAIT_MS)
        line = panel.errors[0]
        assert address in line and "\n" not in line and ("no partial result" in line or "no dask worker" in line)
        box = panel.cluster_box
        box.set_choice(ClusterChoice())  # the window goes on searching in one process
        assert _found(qtbot, panel, "excerpts") == local
