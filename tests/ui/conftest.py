"""Qt fixtures for the window tests: settings in tmp_path, the demo data, a window
that is closed (and its loader threads joined) after each test, and a check that
no thread is left running."""

from __future__ import annotations

import gc
import threading

import pytest
from PySide6.QtCore import QSettings

from app.io.demo_files import ensure_demo_data


@pytest.fixture(autouse=True)
def _settings_in_tmp(tmp_path):
    """QSettings (INI, user scope) go to tmp_path, so no test sees another's or the user's settings."""
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(tmp_path / "settings"))
    yield


@pytest.fixture(autouse=True)
def _garbage_collected_on_the_gui_thread():
    """The window turns automatic GC off (it collects on a GUI-thread timer, see MainWindow); collect
    here, on the main thread, and give the rest of the test session its automatic GC back."""
    yield
    gc.collect()
    gc.enable()


@pytest.fixture(autouse=True)
def _no_thread_left_running():
    before = set(threading.enumerate())
    yield
    left = [t for t in threading.enumerate() if t not in before and t.is_alive()
            and not isinstance(t, threading._DummyThread)]
    assert not left, f"threads left running after the test: {left}"


@pytest.fixture(scope="session")
def demo():
    return ensure_demo_data()


@pytest.fixture
def make_window(qtbot):
    """Factory of main windows; each is closed at the end and must leave no load running."""
    from app.ui.window.main_window import MainWindow
    windows = []

    def make():
        window = MainWindow()
        window.resize(1280, 800)
        window.show()
        qtbot.waitExposed(window)
        window.activateWindow()  # window shortcuts (Space, arrows) need the active window
        qtbot.waitUntil(window.isActiveWindow)
        windows.append(window)
        return window

    yield make
    for window in windows:
        window.close()
        assert not window.files.loader.busy, "a file load was still running after close"
        window.deleteLater()


@pytest.fixture
def window(make_window):
    return make_window()


@pytest.fixture
def wait_opened(qtbot):
    """``wait_opened(window, overlay=False)``: wait until the window shows a document (and the Xsens
    overlay if asked) and no load is running."""
    def wait(window, overlay: bool = False, timeout: int = 60_000):
        qtbot.waitUntil(lambda: window.session.document is not None and not window.files.loader.busy
                        and (window.session.overlay is not None or not overlay), timeout=timeout)
    return wait


@pytest.fixture
def demo_window(window, demo, wait_opened):
    """A window on the demo C3D with the simulated Xsens recording opened beside it."""
    window.files.open(demo.c3d)
    window.files.open_measured(demo.xsens)
    wait_opened(window, overlay=True)
    return window
