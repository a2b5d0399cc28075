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


class FileWrites:
    """Every file write the process makes while it is :meth:`recording`: (thread name, on the main thread, path).

    Hooks what writes reach the disk through: ``open``/``io.open`` in a writing mode (the handle's
    ``write``/``writelines``/``flush``/``close`` are recorded, so rows appended to a file opened elsewhere
    count where they are written), ``os.open`` with a writing flag and ``os.write`` on such a descriptor (the
    raw log), and ``os.replace``/``os.rename`` (every atomic write's commit, app.io.atomic).
    """

    def __init__(self, monkeypatch):
        import builtins
        import io
        import os
        import threading

        self.events: list[tuple[str, bool, str]] = []
        self._on = False
        self._fds: dict[int, str] = {}
        real_open, real_os_open, real_write = io.open, os.open, os.write
        real_replace, real_rename = os.replace, os.rename

        def note(path) -> None:
            if self._on:
                thread = threading.current_thread()
                self.events.append((thread.name, thread is threading.main_thread(), str(path)))

        writes = self

        class Handle:
            def __init__(self, handle, path):
                self._handle, self._path = handle, path

            def __getattr__(self, name):
                return getattr(self._handle, name)

            def __iter__(self):
                return iter(self._handle)

            def __enter__(self):
                self._handle.__enter__()
                return self

            def __exit__(self, *exc):
                note(self._path)
                return self._handle.__exit__(*exc)

            def write(self, text):
                note(self._path)
                return self._handle.write(text)

            def writelines(self, lines):
                note(self._path)
                return self._handle.writelines(lines)

            def flush(self):
                note(self._path)
                return self._handle.flush()

            def close(self):
                note(self._path)
                return self._handle.close()

        def named(file, dir_fd=None) -> str:
            """The path a write goes to: a descriptor by the path it was opened as (the exports are
            created with os.open relative to their folder's descriptor, then wrapped by open(fd))."""
            if isinstance(file, int):
                return self._fds.get(file) or os.readlink(f"/proc/self/fd/{file}")
            if dir_fd is not None and not os.path.isabs(file):
                return os.path.join(os.readlink(f"/proc/self/fd/{dir_fd}"), os.fsdecode(file))
            return str(file)

        def hooked_open(file, mode="r", *args, **kwargs):
            handle = real_open(file, mode, *args, **kwargs)
            if isinstance(mode, str) and any(c in mode for c in "wax+"):
                path = named(file)
                note(path)
                return Handle(handle, path)
            return handle

        def hooked_os_open(path, flags, *args, **kwargs):
            fd = real_os_open(path, flags, *args, **kwargs)
            if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND):
                self._fds[fd] = named(path, kwargs.get("dir_fd"))
                note(self._fds[fd])
            return fd

        def hooked_write(fd, data):
            if fd in self._fds:
                note(self._fds[fd])
            return real_write(fd, data)

        def hooked_replace(src, dst, *args, **kwargs):
            note(dst)
            return real_replace(src, dst, *args, **kwargs)

        def hooked_rename(src, dst, *args, **kwargs):
            note(dst)
            return real_rename(src, dst, *args, **kwargs)

        for module in (builtins, io):
            monkeypatch.setattr(module, "open", hooked_open)
        monkeypatch.setattr(os, "open", hooked_os_open)
        monkeypatch.setattr(os, "write", hooked_write)
        monkeypatch.setattr(os, "replace", hooked_replace)
        monkeypatch.setattr(os, "rename", hooked_rename)

    def start(self) -> None:
        self._on = True

    def stop(self) -> None:
        self._on = False

    def on_main_thread(self, under=None) -> list[str]:
        """The paths written on the main (GUI) thread, optionally only those under folder ``under``."""
        return sorted({p for _t, main, p in self.events if main and (under is None or p.startswith(str(under)))})

    def paths(self, under=None) -> set[str]:
        return {p for _t, _main, p in self.events if under is None or p.startswith(str(under))}


@pytest.fixture
def file_writes(monkeypatch):
    """A :class:`FileWrites`: call ``start()`` before the part of the test whose writes it records."""
    return FileWrites(monkeypatch)
