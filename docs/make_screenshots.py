"""Screenshots of the real window (inspect workspace, 1280x720) for docs/gui.md (run under Xvfb).

    xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_screenshots.py [--data ../shared/data]

Writes docs/screenshots/*.png: the window while it starts (the shell, progress in
the status bar), the demo take with its Xsens overlay during the arm
rotations (the paper's Fig. 3 motion), a selected marker with labels and its
trajectory, an HDM05 C3D take and an HDM05 AMC skeleton motion when the shared
data is available, and the demo's Xsens recording on its own (sensor frames).  Settings go to a temporary folder so the user's layout does not
leak into the pictures.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402

OUT = ROOT / "docs" / "screenshots"


def settle(app: QApplication, ms: int = 300) -> None:
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def grab(window, name: str) -> Path:
    window.view3d.render()
    settle(QApplication.instance())
    path = OUT / name
    # grabWindow reads the X server's framebuffer, which holds the OpenGL view too (QWidget.grab does not).
    window.screen().grabWindow(window.winId()).save(str(path), "PNG")
    print(path)
    return path


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="xmodal-shots-")
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, tmp)
    os.environ.setdefault("XMODAL_CACHE", str(Path(tmp) / "cache"))
    app = QApplication(sys.argv[:1])
    from app.io.demo_files import ensure_demo_data
    from app.ui.window.main_window import MainWindow
    from app.ui.window.startup import Startup
    # the way `xmodal` starts: the shell paints, the rest loads after it with progress, then the demo data
    window = MainWindow(compose=False)
    window.resize(1280, 720)
    startup = Startup(window, None)
    steps: list[str] = []
    startup.runner.progress.connect(lambda _done, _total, message: steps.append(message))
    window.show()
    startup.start_when_shown()
    wait_until(lambda: any("3D view" in step for step in steps) or window.composed)
    settle(app)
    window.screen().grabWindow(window.winId()).save(str(OUT / "startup.png"), "PNG")
    print(OUT / "startup.png")
    wait_until(lambda: window.composed and window.session.overlay is not None and not window.files.loader.busy)
    startup.shutdown()
    demo = ensure_demo_data()
    session = window.session
    session.set_sensor("left_lower_arm")
    session.set_time(6.0)  # inside the arm rotations (the paper's Fig. 3 motion, first in the take)
    window.plots.plots["pitch"].setXRange(0.0, 9.5, padding=0)
    window.view3d.camera_preset("reset")
    grab(window, "main_window_demo.png")

    session.set_option("labels", True)
    session.set_selection("LWRA")
    session.set_time(12.0)
    window.plots.plots["pitch"].setXRange(0.0, 47.0, padding=0)
    window.view3d.camera_preset("front")
    grab(window, "selection_labels_trajectory.png")
    session.set_option("labels", False)
    session.set_selection("")

    def shot_of(path: Path, sensor: str, time_s: float, preset: str, name: str) -> None:
        if not path.is_file():
            return
        window.files.open(path)
        wait_until(lambda: session.document is not None and session.document.path == path
                   and not window.files.loader.busy)
        session.set_sensor(sensor)
        session.set_time(time_s)
        window.view3d.camera_preset(preset)
        grab(window, name)

    session.set_measured(None)
    shot_of(args.data / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d", "right_lower_leg", 20.0, "side",
            "hdm05_c3d_side.png")
    # a skeleton: bones as tubes, joints as spheres (its ASF is found in hdm05/asf)
    shot_of(args.data / "hdm05" / "cut_amc" / "squat1Reps" / "HDM_mm_squat1Reps_037_120.amc", "hip", 0.5, "reset",
            "hdm05_amc_skeleton.png")
    # an Xsens recording on its own: its sensors' frames on the reference pose, no empty floor
    window.files.open(demo.xsens, as_document=True)  # its own document, not an overlay of the AMC shown
    wait_until(lambda: session.document is not None and session.document.is_inertial and not window.files.loader.busy)
    session.set_time(6.0)
    grab(window, "inertial_only.png")
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
