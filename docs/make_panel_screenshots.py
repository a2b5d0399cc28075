"""Screenshots of the capture, retrieval, paired-playback and evaluation panels for docs/panels.md (under Xvfb).

    xvfb-run -a -s "-screen 0 1600x1000x24" python docs/make_panel_screenshots.py \
        [--data ../shared/data] [--library DIR] [--capture-only]

Writes docs/screenshots/capture_preview.png (connected to the demo device, not
recording: live triads on the reference pose, scrolling plots, preview
counters), capture_places.png (the "Body places…" dialog), capture_panel.png
(recording: the take's counters and raw log), retrieval_panel.png
(an HDM05 squat of actor mm as the query against the HDM05 cut library, the
ranked table and the best hit in paired playback) and evaluation_view.png
(actors mm and tr as queries against bd, bk, dg).  The HDM05 cut library is
indexed into ``--library`` (a temporary folder by default).  Settings go to a
temporary folder so the user's layout does not leak into the pictures.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QSettings, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402

OUT = ROOT / "docs" / "screenshots"


def settle(ms: int = 400) -> None:
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def grab(window, name: str) -> Path:
    window.resize(1600, 1000)  # long wrapped labels (paths) may have grown it past the screen
    settle()
    path = OUT / name
    # grabWindow reads the X server's framebuffer, which holds the OpenGL views too (QWidget.grab does not).
    window.screen().grabWindow(window.winId()).save(str(path), "PNG")
    print(path)
    return path


def make_window(temp: Path):
    from app.ui.window.main_window import MainWindow
    from app.ui.window.panels import install_panels
    window = MainWindow()
    window.resize(1600, 1000)
    window.move(0, 0)
    window.show()
    panels = getattr(window, "panels", None) or install_panels(window, window.session)  # the window has them
    panels["capture"].form.set_out_root(temp / "takes")
    return window, panels


def capture_shot(temp: Path) -> None:
    from app.state.capture.device import DEMO_PORT
    window, panels = make_window(temp)
    capture = panels["capture"]
    dock_type = type(panels["docks"]["Capture"])
    panels["docks"]["Capture"].raise_()
    window.findChild(dock_type, "inspector").hide()
    window.findChild(dock_type, "plots").hide()  # no file is open: the live plots are in the panel
    window.resizeDocks([panels["docks"]["Capture"]], [620], Qt.Orientation.Horizontal)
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
    wait_until(lambda: capture.state == "idle")
    window.close()


def retrieval_shots(temp: Path, data: Path, library: Path) -> None:
    from app.io.library import index_folder
    cut = data / "hdm05" / "cut_amc"
    print(index_folder(cut, library).summary())
    window, panels = make_window(temp)
    retrieval, paired, evaluation = panels["retrieval"], panels["paired"], panels["evaluation"]
    docks = panels["docks"]
    window.findChild(type(docks["Retrieval"]), "inspector").hide()
    window.findChild(type(docks["Retrieval"]), "plots").show()
    docks["Retrieval"].raise_()
    window.resizeDocks([docks["Retrieval"]], [560], Qt.Orientation.Horizontal)
    retrieval.open_library(library)
    wait_until(lambda: retrieval.opened is not None)
    window.files.open(cut / "squat1Reps" / "HDM_mm_squat1Reps_037_120.amc")
    wait_until(lambda: window.session.document is not None and not window.files.loader.busy)
    done = []
    retrieval.rankingChanged.connect(lambda: done.append(1))
    retrieval.set_range(0.3, 1.6)  # the query: a time range selected in the plots
    retrieval.search()
    wait_until(lambda: done)
    retrieval.table.select_row(1)
    wait_until(lambda: paired.pair is not None)
    window.resizeDocks([docks["Paired playback"]], [380], Qt.Orientation.Vertical)
    wait_until(lambda: paired.step > 40)
    paired.pause()
    grab(window, "retrieval_panel.png")
    docks["Evaluation"].show()
    docks["Paired playback"].hide()
    window.findChild(type(docks["Retrieval"]), "plots").hide()
    evaluation.actors_edit.setText("mm, tr")
    finished = []
    evaluation.evaluated.connect(lambda: finished.append(1))
    evaluation.run()
    wait_until(lambda: finished, 300)
    ev = evaluation.result.evaluations[evaluation.feature_set]
    evaluation.show_cell(list(ev.classes).index("squat1Reps"), list(ev.classes).index("squat1Reps"))
    window.resizeDocks([docks["Evaluation"]], [1040], Qt.Orientation.Horizontal)
    grab(window, "evaluation_view.png")
    window.close()


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--library", type=Path, default=None)
    parser.add_argument("--capture-only", action="store_true", help="only the capture panel's screenshots")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    temp = Path(tempfile.mkdtemp(prefix="xmodal-shots-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    app = QApplication.instance() or QApplication(sys.argv)
    capture_shot(temp)
    if (args.data / "hdm05" / "cut_amc").is_dir() and not args.capture_only:
        retrieval_shots(temp, args.data, args.library or temp / "library")
    elif not args.capture_only:
        print(f"{args.data}: no HDM05 cut database; only the capture screenshots were made")
    app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
