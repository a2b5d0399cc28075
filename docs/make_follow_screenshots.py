"""Screenshots of the follow camera (issue 24, point 1): the demo played to 5.6 s (arms out) and 21.2 s
(jumping jack), where the body used to leave the view, at 1280x720 and 1600x1000 (run under Xvfb).

    xvfb-run -a -s "-screen 0 1600x1000x24" python docs/make_follow_screenshots.py
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QSettings  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until  # noqa: E402

OUT = ROOT / "docs" / "screenshots"


def main() -> int:
    tmp = tempfile.mkdtemp(prefix="xmodal-shots-")
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, tmp)
    os.environ.setdefault("XMODAL_CACHE", str(Path(tmp) / "cache"))
    app = QApplication(sys.argv[:1])
    sys.path.insert(0, str(ROOT / "docs"))
    from make_screenshots import settle

    from app.io.demo_files import ensure_demo_data
    from app.ui.window.main_window import MainWindow
    demo = ensure_demo_data()
    window = MainWindow()
    window.show()
    window.files.open(demo.c3d)
    wait_until(lambda: window.session.document is not None and not window.files.loader.busy)
    session = window.session
    for width, height in ((1280, 720), (1600, 1000)):
        window.resize(width, height)
        settle(app, 500)
        session.set_frame(0)
        window.view3d.camera_preset("reset")
        for seconds in (5.6, 21.2):
            for frame in range(session.frame, round(seconds * session.rate) + 1, 2):  # played, not jumped
                session.set_frame(frame)
            window.view3d.render()
            settle(app, 400)
            path = OUT / f"follow_{seconds:g}s_{width}x{height}.png"
            window.screen().grabWindow(window.winId()).save(str(path), "PNG")
            print(path)
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
