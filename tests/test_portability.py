"""Nothing POSIX-only on the way to the window or any command but simulate-mtx, and the demo device on
every OS.  Windows lacks pty, termios, fcntl, tty and grp; these tests run the imports (and a recording
through the demo device's ``xmodalsim://`` port) in a subprocess where those modules cannot be imported.

pyserial itself picks its platform backend at import (termios/fcntl on POSIX, the Win32 API on Windows),
so the subprocess imports pyserial first, then forgets the blocked modules and installs the blocker: every
later import of them, by any xmodal module, fails as it would on Windows.  Windows' ``msvcrt`` (the file lock
xmodal takes there) is stood in by a byte-range lock made before the blocker.
"""

from __future__ import annotations

import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import app

REPO = Path(app.__file__).resolve().parent.parent
POSIX_ONLY = ("pty", "termios", "fcntl", "tty", "grp")

BLOCKER = f"""
import sys
import serial, serial.tools.list_ports  # pyserial's own platform backend (serialwin32 on Windows)
BLOCKED = {POSIX_ONLY!r}
if "msvcrt" not in sys.modules:  # on POSIX: Windows' msvcrt.locking stood in by a byte-range lock (lockf)
    import fcntl as _fcntl
    import getpass, subprocess  # noqa: F401 -- these take "msvcrt imports" for Windows: imported before it does
    import types as _types

    _msvcrt = _types.ModuleType("msvcrt")
    _msvcrt.LK_UNLCK, _msvcrt.LK_LOCK, _msvcrt.LK_NBLCK = 0, 1, 2

    def _locking(fd, mode, nbytes):
        if mode == _msvcrt.LK_UNLCK:
            _fcntl.lockf(fd, _fcntl.LOCK_UN, nbytes)
        else:  # raises OSError when held elsewhere and not waiting, as msvcrt does
            _fcntl.lockf(fd, _fcntl.LOCK_EX | (_fcntl.LOCK_NB if mode == _msvcrt.LK_NBLCK else 0), nbytes)

    _msvcrt.locking = _locking
    sys.modules["msvcrt"] = _msvcrt
for name in BLOCKED:
    sys.modules.pop(name, None)

class PosixOnly:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked: POSIX only)", name=name)
        return None

sys.meta_path.insert(0, PosixOnly())
"""


def every_module() -> list[str]:
    names = [m.name for m in pkgutil.walk_packages(app.__path__, "app.") if m.name != "app.__main__"]
    assert len(names) > 100 and "app.ui.window.main_window" in names, "the walk found too few modules"
    return names


def run_blocked(code: str, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO), QT_QPA_PLATFORM="offscreen")
    return subprocess.run([sys.executable, "-c", BLOCKER + code], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=timeout)


def test_the_blocker_blocks():
    """Guard against a vacuous check: with the blocker, importing termios must fail."""
    out = run_blocked("import termios", REPO)
    assert out.returncode != 0 and "blocked: POSIX only" in out.stderr


def test_every_module_imports_without_posix_only_modules():
    code = ("import importlib\n"
            f"for name in {every_module()!r}:\n"
            "    importlib.import_module(name)\n"
            "import app.main\n"
            "app.main.build_parser()  # every subcommand's module and arguments\n"
            "print('imported', len(sys.modules))\n")
    out = run_blocked(code, REPO)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.startswith("imported")


def test_simulate_mtx_says_so_where_there_is_no_pty(tmp_path):
    code = ("import os\n"
            "del os.openpty  # a system without pseudo-terminals\n"
            "from app.main import main\n"
            "sys.exit(main(['simulate-mtx', '--duration', '1']))\n")
    out = run_blocked(code, tmp_path)
    assert out.returncode == 2, out.stderr[-3000:]
    assert out.stderr.count("\n") == 1 and "pseudo-terminal" in out.stderr and "xmodalsim://demo" in out.stderr


def test_the_demo_device_records_a_take_through_its_url_without_posix_only_modules(tmp_path):
    code = f"""
import time
from pathlib import Path
from app.io.xsens.trial import read_xsens_trial
from app.state.capture.device import (CaptureRequest, close_connection, open_connection, start_recording,
                                   stop_recording)
session, demo = open_connection(CaptureRequest("unused"), 5)
assert demo.port.startswith("xmodalsim://"), demo.port
try:
    recorder = start_recording(session, Path({str(tmp_path / "take")!r}), demo.mapping())
    while recorder.poll().samples < 100 and not recorder.ended:
        time.sleep(0.02)
    result = stop_recording(recorder)
finally:
    close_connection((session, demo))
back = read_xsens_trial({str(tmp_path / "take")!r}, demo.mapping())
print(result.status.samples, result.status.dropped, len(result.exports), back.n_frames, sorted(back.names))
print(",".join(sorted(m for m in {POSIX_ONLY!r} if m in sys.modules)) or "none")
"""
    out = run_blocked(code, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    counts, loaded = out.stdout.strip().splitlines()[-2:]
    samples, dropped, exports, frames = (int(v) for v in counts.split()[:4])
    assert samples >= 100 and dropped == 0 and exports == 5 and frames == samples
    assert loaded == "none"
