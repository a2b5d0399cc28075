"""Screenshots of capture in every workspace (issue 24, points 3 and 4), at the screen's size (under Xvfb).

    xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_capture_screenshots.py
    xvfb-run -a -s "-screen 0 1600x1000x24" python docs/make_capture_screenshots.py

With the demo C3D and its Xsens overlay open, connected to the demo device
(``xmodalsim://demo``), writes into docs/screenshots, ``WxH`` the window's size:

* ``capture_<workspace>_WxH.png``: Capture ▸ Capture in each workspace (inspect,
  retrieve, capture), previewing the stream: the panel at the side's whole height,
  the plots and their headers on the live stream;
* ``capture_recording_WxH.png``: recording (capture workspace);
* ``capture_take_front_WxH.png``: after Stop, still connected: the take in front
  (plots and 3D view), the panel's own plots still live.

Settings go to a temporary folder so the user's layout does not leak into the pictures.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402

OUT = ROOT / "docs" / "screenshots"


def settle(ms: int = 500) -> None:
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def grab(window, name: str) -> None:
    settle()
    path = OUT / name
    window.screen().grabWindow(window.winId()).save(str(path), "PNG")  # holds the OpenGL 3D view too
    print(path)


def main() -> int:
    temp = Path(tempfile.mkdtemp(prefix="xmodal-shots-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    app = QApplication.instance() or QApplication(sys.argv)
    from app.io.demo_files import ensure_demo_data
    from app.state.capture.device import DEMO_PORT
    from app.ui.window.main_window import MainWindow

    screen = app.primaryScreen().geometry()
    size = (screen.width(), screen.height())
    tag = f"{size[0]}x{size[1]}"
    OUT.mkdir(parents=True, exist_ok=True)
    window = MainWindow()
    window.resize(*size)
    window.move(0, 0)
    window.show()
    demo = ensure_demo_data()
    window.files.open(demo.c3d)
    window.files.open_measured(demo.xsens)
    wait_until(lambda: window.session.overlay is not None and not window.files.loader.busy, 120)
    capture = window.panels["capture"]
    capture.form.set_out_root(temp / "takes")
    capture.form.port_box.setCurrentText(DEMO_PORT)
    menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Capture")
    show_panel = next(a for a in menu.actions() if a.text() == "Capture")
    for workspace in ("inspect", "retrieve", "capture"):
        window.workspaces.switch(workspace)
        if window.panels["docks"]["Capture"].isHidden():
            show_panel.trigger()  # Capture ▸ Capture
        if capture.state == "idle":
            capture.connect_device()
            wait_until(lambda: capture.state == "connected", 60)
            wait_until(lambda: capture.preview.preview_status is not None
                       and capture.preview.preview_status.elapsed_s > 6.0, 60)
        grab(window, f"capture_{workspace}_{tag}.png")
    capture.record()
    wait_until(lambda: capture.preview.last_status is not None and capture.preview.last_status.elapsed_s > 6.0, 60)
    grab(window, f"capture_recording_{tag}.png")
    capture.stop()
    wait_until(lambda: capture.state == "connected" and capture.last_result is not None, 60)
    wait_until(lambda: window.session.document.path == capture.last_recording and not window.files.loader.busy, 120)
    window.session.set_time(2.0)
    grab(window, f"capture_take_front_{tag}.png")
    capture.disconnect_device()
    wait_until(lambda: capture.state == "idle", 30)
    window.close()
    app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
