"""Make docs/screenshots/reconstruction_result.png: a reconstruction result opened in the window, at 1280x720.

Run under a display (``xvfb-run -a -s "-screen 0 1280x720x24" python docs/make_reconstruction_result_screenshot.py``)
with ``XMODAL_SHARED_DATA`` (default ../shared/data).  ``xmodal reconstruct`` turns actor tr's held-out squat
(its virtual units) into a body from a library of actors bd and bk's squats (links in a temporary folder, the
same as tests/ui/test_reconstruction_result.py); the window opens the result's folder and shows the
reconstructed body with the measured units' frames on it (paler, longer triads) and the measured curves
dashed over the body's virtual-sensor curves, at the bottom of the squat.  Settings go to a temporary folder.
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
from docs.make_panel_screenshots import grab, make_window  # noqa: E402
from tests.ui.test_reconstruction_result import make_result  # noqa: E402


def main() -> int:
    shared = Path(os.environ.get("XMODAL_SHARED_DATA", ROOT.parent / "shared" / "data"))
    temp = Path(tempfile.mkdtemp(prefix="xmodal-result-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    app = QApplication.instance() or QApplication(sys.argv)
    out = make_result(shared, temp)
    window, _panels = make_window(temp)
    window.workspaces.switch("inspect")
    window.files.open(out.parent)
    wait_until(lambda: window.session.overlay is not None and not window.files.loader.busy, 120)
    wait_until(lambda: window.measured_units.layer is not None, 30)
    window.session.set_sensor("left_lower_leg")
    window.session.set_frame(int(0.45 * window.session.n_frames))
    grab(window, "reconstruction_result.png")
    window.close()
    app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
