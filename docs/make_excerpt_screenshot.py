"""Make docs/screenshots/retrieval_excerpts.png: excerpt search in the retrieval panel, at 1280x720.

Run under a display (``xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_excerpt_screenshot.py``).
The library holds two long takes of the demo performer (the demo take, every
motion class once, ~45 s; and jumping jacks, squats, arm rotations, 6 s each)
and a few short clips; the query is a squat clip that is not in it.  The panel
finds the 10 best excerpts; the best long-take excerpt plays against the query
in the paired playback tab.  Settings go to a temporary folder.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QSettings  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402
from docs.make_panel_screenshots import grab, make_window  # noqa: E402


def write_takes(root: Path) -> Path:
    """The long takes and clips of the library under ``root``; returns the query clip (outside it)."""
    from app.core.demo import generate_clip, generate_demo, generate_take, make_body, make_movement
    from app.io.c3d.file import write_c3d
    (root / "takes").mkdir(parents=True)
    write_c3d(generate_demo(3).markers, root / "takes" / "demo_take.c3d")
    body = make_body(1.0, seed=7)
    moves = [make_movement(c, body, 6.0, seed=7 + n) for n, c in enumerate(("jumping_jack", "squat", "rotate_arms"))]
    write_c3d(generate_take(moves, body=body, seed=7).markers, root / "takes" / "three_moves.c3d")
    for number, motion_class in enumerate(("squat", "jumping_jack", "rotate_arms"), start=1):
        (root / motion_class).mkdir()
        write_c3d(generate_clip(motion_class, seed=20 + number, duration=4.0).markers,
                  root / motion_class / f"{motion_class}_{number}.c3d")
    query = root.parent / "squat_query.c3d"
    write_c3d(generate_clip("squat", seed=11, duration=4.0).markers, query)
    return query


def main() -> int:
    from app.io.library import index_folder
    temp = Path(tempfile.mkdtemp(prefix="xmodal-excerpts-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    app = QApplication.instance() or QApplication(sys.argv)
    query = write_takes(temp / "root" / "lib")
    print(index_folder(temp / "root" / "lib", temp / "library").summary())
    window, panels = make_window(temp)
    retrieval, paired = panels["retrieval"], panels["paired"]
    window.workspaces.switch("retrieve")
    retrieval.open_library(temp / "library")
    wait_until(lambda: retrieval.opened is not None, 120)
    window.files.open(query)
    wait_until(lambda: window.session.document is not None and not window.files.loader.busy)
    done = []
    retrieval.rankingChanged.connect(lambda: done.append(1))
    retrieval.set_mode("excerpts")
    retrieval.search()
    wait_until(lambda: done, 120)
    row = next(r for r, h in enumerate(retrieval.excerpt_search.hits) if h.record.name.endswith("_take.c3d")
               or h.record.name == "three_moves.c3d")
    retrieval.excerpt_search.table.select_row(row)
    wait_until(lambda: paired.pair is not None and window.documents.currentWidget() is paired, 60)
    wait_until(lambda: paired.step > 40)
    paired.pause()
    grab(window, "retrieval_excerpts.png")
    for r, h in enumerate(retrieval.excerpt_search.hits, start=1):
        print(r, f"{h.cost:.3f}", f"{h.start_s:.2f}-{h.end_s:.2f}", h.record.label, h.record.name)
    window.close()
    app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
