"""Can Qt open a window here?  Checked before the QApplication exists, because Qt aborts the process
(SIGABRT, a core dump) when it cannot load its platform plugin, instead of raising.

:func:`display_problem` returns one line saying what is missing and how to get it, or "" when a
window can open.  Linux only (elsewhere Qt brings what it needs).  Qt-free on purpose: it runs
before Qt is touched.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

HEADLESS_PLATFORMS = {"offscreen", "minimal", "vnc", "eglfs", "linuxfb", "vkkhrdisplay"}
# the X11 libraries Qt's xcb platform plugin loads (Qt >= 6.5), with the Debian/Ubuntu package of each
XCB_LIBRARIES = (("libxcb-cursor.so.0", "libxcb-cursor0"), ("libxkbcommon-x11.so.0", "libxkbcommon-x11-0"),
                 ("libxcb-icccm.so.4", "libxcb-icccm4"), ("libxcb-keysyms.so.1", "libxcb-keysyms1"),
                 ("libxcb-image.so.0", "libxcb-image0"), ("libxcb-render-util.so.0", "libxcb-render-util0"),
                 ("libxcb-shape.so.0", "libxcb-shape0"), ("libxcb-xkb.so.1", "libxcb-xkb1"))
HEADLESS_HINT = "the headless commands need no display (xmodal --help)"


def _loadable(library: str) -> bool:
    try:
        ctypes.CDLL(library)
    except OSError:
        return False
    return True


def _local_x_socket_missing(display: str) -> bool:
    """True when ``display`` names a local X server (":1", "unix:1.0") whose socket does not exist."""
    host, _, rest = display.partition(":")
    if host not in ("", "unix") or not rest:
        return False  # a remote display (ssh -X, TCP): only connecting would tell
    number = rest.split(".")[0]
    return number.isdigit() and not Path(f"/tmp/.X11-unix/X{number}").exists()


def display_problem(environ=None, platform: str | None = None, loadable=_loadable) -> str:
    """One line saying why no window can open here, or "" when one can.

    Parameters
    ----------
    environ : mapping, optional
        The environment (default ``os.environ``).
    platform : str, optional
        ``sys.platform`` (for tests).
    loadable : callable, optional
        ``loadable(soname) -> bool`` (for tests).
    """
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if not platform.startswith("linux"):
        return ""
    qpa = environ.get("QT_QPA_PLATFORM", "").split(":")[0].strip().lower()
    if qpa in HEADLESS_PLATFORMS:
        return ""
    display, wayland = environ.get("DISPLAY", ""), environ.get("WAYLAND_DISPLAY", "")
    if qpa.startswith("wayland") or (not qpa and wayland and not display):
        return "" if wayland else ("xmodal: no display: QT_QPA_PLATFORM asks for Wayland but WAYLAND_DISPLAY is "
                                   f"not set; run it inside a desktop session; {HEADLESS_HINT}")
    if not display:
        return ("xmodal: no display: DISPLAY is not set, so the window cannot open; run it in a desktop session, "
                f"over ssh -X, or under a virtual display (xvfb-run -a xmodal); {HEADLESS_HINT}")
    if _local_x_socket_missing(display):
        return (f"xmodal: no display: DISPLAY={display} names no running X server; start one (xvfb-run -a xmodal) "
                f"or set DISPLAY to a running one; {HEADLESS_HINT}")
    missing = [(lib, package) for lib, package in XCB_LIBRARIES if not loadable(lib)]
    if missing:
        return ("xmodal: Qt cannot open a window: missing " + ", ".join(lib for lib, _ in missing)
                + "; install them with: sudo apt install " + " ".join(package for _, package in missing)
                + f" (other systems: the packages providing them); {HEADLESS_HINT}")
    return ""
