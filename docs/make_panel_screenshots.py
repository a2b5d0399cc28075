"""Screenshots of the capture and retrieve workspaces for docs/panels.md, at 1280x720 (under Xvfb).

    xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_panel_screenshots.py \
        [--data ../shared/data] [--library DIR] [--capture-only | --retrieval-only] [--size 1600x1000]

Writes docs/screenshots/capture_preview.png (capture workspace, connected to the
demo device, not recording: live triads on the reference pose, the plots
following the stream, preview counters), capture_places.png (the "Body places…"
dialog), capture_panel.png (recording: the take's counters and raw log),
capture_take_opened.png (after Stop: the take opened as its own document),
retrieval_panel.png (retrieve workspace: an HDM05 squat of actor mm as the query
against the HDM05 cut library, the ranked table), paired_playback.png (the best
hit in the paired playback tab) and evaluation_view.png (the evaluation tab:
actors mm and tr as queries against bd, bk, dg).  The HDM05 cut library is
indexed into ``--library`` (a temporary folder by default).  Settings go to a
temporary folder so the user's layout does not leak into the pictures.  With ``--size WxH`` other than
1280x720 (the screen must be as large) the names get ``_WxH`` before ``.png``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402

OUT = ROOT / "docs" / "screenshots"


def settle(ms: int = 400) -> None:
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


SIZE = (1280, 720)


def grab(window, name: str) -> Path:
    assert (window.width(), window.height()) == SIZE, (window.width(), window.height())  # never grown
    settle()
    if SIZE != (1280, 720):
        name = name.replace(".png", f"_{SIZE[0]}x{SIZE[1]}.png")
    path = OUT / name
    # grabWindow reads the X server's framebuffer, which holds the OpenGL views too (QWidget.grab does not).
    window.screen().grabWindow(window.winId()).save(str(path), "PNG")
    print(path)
    return path


def make_window(temp: Path):
    from app.ui.window.main_window import MainWindow
    from app.ui.window.panels import install_panels
    window = MainWindow()
    window.resize(*SIZE)
    window.move(0, 0)
    window.show()
    panels = getattr(window, "panels", None) or install_panels(window, window.session)  # the window has them
    panels["capture"].form.set_out_root(temp / "takes")
    return window, panels


def capture_shot(temp: Path) -> None:
    from app.state.capture.device import DEMO_PORT
    window, panels = make_window(temp)
    capture = panels["capture"]
    window.workspaces.switch("capture")
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_device()
    wait_until(lambda: capture.state == "connected")
    preview = capture.preview
    wait_until(lambda: preview.preview_status is not None and preview.preview_status.elapsed_s > 6.0)
    grab(window, "capture_preview.png")
    capture.edit_places()
    settle()
    capture.places_dialog.grab().save(str(OUT / "capture_places.png"), "PNG")
    print(OUT / "capture_places.png")
    capture.places_dialog.reject()
    capture.record()
    wait_until(lambda: capture.last_status is not None and capture.last_status.elapsed_s > 6.0)
    grab(window, "capture_panel.png")
    capture.stop()
    wait_until(lambda: capture.state == "connected" and capture.last_result is not None)
    capture.disconnect_device()
    wait_until(lambda: capture.state == "idle" and window.session.document is not None
               and not window.files.loader.busy)
    window.session.set_time(3.0)
    grab(window, "capture_take_opened.png")
    wait_until(lambda: capture.state == "idle")
    window.close()


def retrieval_shots(temp: Path, data: Path, library: Path) -> None:
    from app.io.library import index_folder
    cut = data / "hdm05" / "cut_amc"
    print(index_folder(cut, library).summary())
    window, panels = make_window(temp)
    retrieval, paired, evaluation = panels["retrieval"], panels["paired"], panels["evaluation"]
    window.workspaces.switch("retrieve")
    retrieval.open_library(library)
    wait_until(lambda: retrieval.opened is not None)
    window.files.open(cut / "squat1Reps" / "HDM_mm_squat1Reps_037_120.amc")
    wait_until(lambda: window.session.document is not None and not window.files.loader.busy)
    done = []
    retrieval.rankingChanged.connect(lambda: done.append(1))
    retrieval.set_range(0.3, 1.6)  # the query: a time range selected in the plots
    retrieval.search()
    wait_until(lambda: done)
    grab(window, "retrieval_panel.png")
    retrieval.table.select_row(1)
    wait_until(lambda: paired.pair is not None and window.documents.currentWidget() is paired)
    wait_until(lambda: paired.step > 40)
    paired.pause()
    grab(window, "paired_playback.png")
    window.show_document(evaluation)
    evaluation.actors_edit.setText("mm, tr")
    finished = []
    evaluation.evaluated.connect(lambda: finished.append(1))
    evaluation.run()
    wait_until(lambda: finished, 300)
    ev = evaluation.result.evaluations[evaluation.feature_set]
    evaluation.show_cell(list(ev.classes).index("squat1Reps"), list(ev.classes).index("squat1Reps"))
    grab(window, "evaluation_view.png")
    window.close()


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--library", type=Path, default=None)
    parser.add_argument("--capture-only", action="store_true", help="only the capture panel's screenshots")
    parser.add_argument("--retrieval-only", action="store_true", help="only the retrieval screenshots")
    parser.add_argument("--size", default="1280x720", help="window size WxH (default 1280x720)")
    args = parser.parse_args()
    global SIZE
    SIZE = tuple(int(v) for v in args.size.split("x"))
    OUT.mkdir(parents=True, exist_ok=True)
    temp = Path(tempfile.mkdtemp(prefix="xmodal-shots-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    app = QApplication.instance() or QApplication(sys.argv)
    if not args.retrieval_only:
        capture_shot(temp)
    if (args.data / "hdm05" / "cut_amc").is_dir() and not args.capture_only:
        retrieval_shots(temp, args.data, args.library or temp / "library")
    elif not args.capture_only:
        print(f"{args.data}: no HDM05 cut database; only the capture screenshots were made")
    app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
