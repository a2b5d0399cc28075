"""Screenshots of the real window on the Neura Sparse walk (issue 11), run under Xvfb:

    xvfb-run -a -s "-screen 0 1600x1000x24" python docs/make_calibration_screenshots.py --size 1600x1000
    xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_calibration_screenshots.py --size 1280x720

Opens the Vicon C3D (its placements are recognised), opens the Xsens folder beside it, takes the
proposed device places (the dialog is captured too), and runs the calibration view on the walking
window with two folds.  Writes docs/screenshots/neura_{places,overlay,calibration,mounted}_<size>.png (the last: the plots after the
mountings were removed from the overlay).  With ``--library LIB`` (an index of HDM05's cut_amc,
``xmodal index ../shared/data/hdm05/cut_amc --out LIB``) it also queries the library with the real units
(hip and shanks, levelled) in the retrieve workspace: neura_query_<size>.png (issue 14).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QSettings  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402
from docs.make_screenshots import OUT, settle  # noqa: E402


def shot(window, name: str) -> None:
    window.view3d.render()
    settle(QApplication.instance(), 500)
    path = OUT / name
    window.screen().grabWindow(0).save(str(path), "PNG")  # the whole screen: dialogs included
    print(path)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--size", default="1600x1000")
    parser.add_argument("--library", type=Path, help="also query this library with the real units")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    tmp = tempfile.mkdtemp(prefix="xmodal-shots-")
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, tmp)
    os.environ.setdefault("XMODAL_CACHE", str(Path(tmp) / "cache"))
    app = QApplication(sys.argv[:1])
    from app.ui.window.main_window import MainWindow
    walk = args.data / "xsens" / "neura_sparse_walk"
    window = MainWindow()
    window.setGeometry(0, 0, width, height)
    window.show()
    window.files.open(walk / "S02-Trial-Walk-1-vicon.c3d")
    wait_until(lambda: window.session.document is not None and not window.files.loader.busy, timeout_s=120)
    window.files.open_measured(walk)
    controller = window.panels["places"]
    wait_until(lambda: controller.dialog is not None and controller.dialog.isVisible(), timeout_s=180)
    shot(window, f"neura_places_{args.size}.png")
    controller.dialog._accept()
    wait_until(lambda: window.session.overlay is not None, timeout_s=60)
    session = window.session
    session.set_sensor("left_lower_leg")
    session.set_time(15.0)
    window.plots.plots["pitch"].setXRange(11.19, 20.74, padding=0)
    window.view3d.camera_preset("reset")
    shot(window, f"neura_overlay_{args.size}.png")
    dock = window.panels["docks"]["Calibration"]
    dock.show()
    dock.raise_()
    panel = window.panels["calibration"]
    panel.set_windows(score_s=(11.19, 20.74))
    panel.run()
    wait_until(lambda: panel.result is not None, timeout_s=180)
    shot(window, f"neura_calibration_{args.size}.png")
    from PySide6.QtWidgets import QDockWidget
    window.findChild(QDockWidget, "plots").raise_()
    shot(window, f"neura_mounted_{args.size}.png")
    if args.library:
        window.workspaces.switch("retrieve")
        retrieval = window.panels["retrieval"]
        retrieval.open_library(args.library)
        wait_until(lambda: retrieval.opened is not None, timeout_s=300)
        retrieval.set_source("measured")
        retrieval.search()
        wait_until(lambda: retrieval.ranking is not None, timeout_s=300)
        shot(window, f"neura_query_{args.size}.png")
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
