"""Run a native reader on a file in a child process first, so a crash costs one file, not the run.

:func:`app.io.c3d.binary.inspect_c3d` checks a C3D file's whole parameter
section before ezc3d sees it, which covers every crash the fuzz corpus
found; but ezc3d is C++ and trusts its input, so ``xmodal index`` (which may
spend minutes on a folder) does not bet the run on that check being complete.
Before a C3D file is read for real, ezc3d opens it in a forked child process
(``os.fork`` is cheap and the child already has ezc3d loaded); if the child
dies of a signal or does not finish in time, the file is reported as failed
and the index run goes on with everything it has read so far.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from app.io.errors import MotionFileError

PROBE_TIMEOUT_S = 300.0


def _probe_with_fork(path: str, timeout: float) -> int | None:
    """Exit status of ezc3d reading ``path`` in a forked child: negative signal number for a crash,
    None for a timeout."""
    import ezc3d  # loaded before the fork, so the child does not import anything

    pid = os.fork()
    if pid == 0:  # the child: read, say nothing, leave without running the parent's cleanup
        code = 0
        try:
            faulthandler.disable()  # a crash here is the expected, reported outcome: no dump of it
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            ezc3d.c3d(path)
        except BaseException:  # noqa: BLE001 -- an exception is a clean refusal, reported by the real read
            code = 1
        os._exit(code)
    deadline = time.monotonic() + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return None
        time.sleep(0.005)


def _probe_with_subprocess(path: str, timeout: float) -> int | None:
    try:
        done = subprocess.run([sys.executable, "-c", "import sys, ezc3d; ezc3d.c3d(sys.argv[1])", path],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None
    return done.returncode if done.returncode >= 0 or os.name != "nt" else 1


def probe_native_reader(path: str | Path, timeout: float = PROBE_TIMEOUT_S) -> None:
    """Raise :class:`MotionFileError` if ezc3d crashes or hangs on the C3D file ``path``.

    Files that are not C3D, and C3D files that :func:`~app.io.c3d.binary.inspect_c3d`
    already refuses, pass through untouched: the normal read reports them.
    """
    path = Path(path)
    if path.suffix.lower() != ".c3d" or not path.is_file():
        return
    from app.io.c3d.binary import inspect_c3d
    try:
        inspect_c3d(path)
    except MotionFileError:
        return
    status = (_probe_with_fork if hasattr(os, "fork") else _probe_with_subprocess)(str(path), timeout)
    if status is None:
        raise MotionFileError(path, f"ezc3d did not finish reading this file in {timeout:g} s")
    if status < 0:
        name = signal.Signals(-status).name if -status in signal.valid_signals() else str(-status)
        raise MotionFileError(path, f"ezc3d crashed reading this file ({name}); the file is damaged")
