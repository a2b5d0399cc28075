"""Make docs/screenshots/retrieval_cluster_search_1280x720.png: an excerpt search on a LocalCluster in progress.

Run under a display (``xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_cluster_search_screenshot.py``).
A library of 18 demo clips (six classes, three takes each, 8 s) is indexed in a temporary folder; the window
searches it on a LocalCluster of two workers (Retrieval ▸ Search on a cluster…), once to load the shards, then
again with one worker's only thread held by a waiting task: the other shard answers and the grab shows the
progress bar at "1/2 shards answered" with Cancel.  Work stealing is off so the held shard waits on its worker.
Settings go to a temporary folder.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ["DASK_DISTRIBUTED__SCHEDULER__WORK_STEALING"] = "False"  # before dask reads its configuration

from PySide6.QtCore import QSettings  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.core.demo import generate_clip  # noqa: E402
from app.io.c3d.file import write_c3d  # noqa: E402
from app.io.demo_files import write_class_clips  # noqa: E402
from app.io.library import index_folder  # noqa: E402
from app.ui.event_wait import wait_until  # noqa: E402
from docs.make_panel_screenshots import grab, make_window  # noqa: E402

CLASSES = ("squat", "jumping_jack", "rotate_arms", "kick", "walk", "punch")


def make_library(temp: Path) -> tuple[Path, Path]:
    """18 demo clips indexed into ``temp/lib``, and a squat query that is not in it."""
    write_class_clips(temp / "clips", CLASSES, takes=3, first=1)
    index_folder(temp / "clips", temp / "lib")
    query = temp / "squat_query.c3d"
    write_c3d(generate_clip("squat", seed=77, duration=4.0).markers, query)
    return temp / "lib", query


def main() -> int:
    import distributed

    from app.state.retrieval.cluster import ClusterChoice

    with tempfile.TemporaryDirectory() as folder:
        temp = Path(folder)
        QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
        library, query = make_library(temp)
        app = QApplication(sys.argv)
        window, panels = make_window(temp)
        window.workspaces.switch("retrieve")
        panel = panels["retrieval"]
        panel.open_library(library)
        wait_until(lambda: panel.opened is not None, 300)
        window.files.open(query)
        wait_until(lambda: window.session.document is not None and not window.files.loader.busy, 300)
        box = panel.cluster_box
        box.set_choice(ClusterChoice("localcluster", 2))
        wait_until(lambda: box.connection.connected and not box.connect_tasks.busy, 300)
        panel.set_mode("excerpts")
        panel.search()  # loads the shards; they stay on the workers
        wait_until(lambda: not panel.search_tasks.busy, 300)
        client = box.connection.client
        gate = distributed.Event("screenshot-gate", client=client)
        held = sorted(client.scheduler_info()["workers"])[0]
        blocker = client.submit(gate.wait, 600, workers=[held], allow_other_workers=False, pure=False)
        wait_until(lambda: sum(len(t) for t in client.processing().values()) == 1, 300)
        panel.search()
        wait_until(lambda: box.progress.format().startswith("1/2 shards answered"), 300)
        grab(window, "retrieval_cluster_search_1280x720.png")
        box.cancel()
        gate.set()
        distributed.wait([blocker], timeout=300)
        wait_until(lambda: not panel.search_tasks.busy, 300)
        window.close()
        del app
    return 0


if __name__ == "__main__":  # the LocalCluster's worker processes import this module again
    sys.exit(main())
