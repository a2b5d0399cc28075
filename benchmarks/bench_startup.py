"""Start-up of the desktop window: from starting ``python -m app`` to the first paint, and to the data shown.

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_startup.py [--rounds 5]

Runs ``python -m app`` (the demo data) with ``XMODAL_STARTUP_REPORT=1``, which makes
the window print when it is first painted (its shell: title, menu bar, status bar
with the start-up progress), when it is composed (every view, dock and menu
built), when the 3D view is first painted and when the files are loaded and
shown; the time is wall time since the process was started (interpreter start and
imports included).  The peers, in the same run, rounds interleaved:
``python -c "import PySide6.QtWidgets"`` (the least any Qt window pays before it
can paint) and ``python -c "import PySide6.QtWidgets, pyvista, pyvistaqt"`` (what
a window that imports its 3D stack first pays).  Prints medians, spread and the load.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MARKS = ("first paint of the window", "window composed", "first paint of the 3D view", "files loaded and shown")
TIMEOUT_S = 120.0


def one_window_run() -> dict[str, float]:
    env = dict(os.environ, XMODAL_STARTUP_REPORT="1", XDG_CONFIG_HOME=tempfile.mkdtemp(prefix="xmodal-startup-"))
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "app"], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    seen: dict[str, float] = {}
    try:
        for line in proc.stdout:
            for mark in MARKS:
                if mark in line and mark not in seen:
                    seen[mark] = time.perf_counter() - start
            if len(seen) == len(MARKS) or time.perf_counter() - start > TIMEOUT_S:
                break
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    return seen


def one_import_run(modules: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", f"import {modules}"], check=True, cwd=ROOT)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    runs, qt, imports = [], [], []
    for _ in range(args.rounds):
        runs.append(one_window_run())
        qt.append(one_import_run("PySide6.QtWidgets"))
        imports.append(one_import_run("PySide6.QtWidgets, pyvista, pyvistaqt"))
    for mark in MARKS:
        values = np.array([r[mark] for r in runs if mark in r])
        if len(values):
            print(f"{mark}: median {np.median(values):.2f} s (min {values.min():.2f}, max {values.max():.2f}, "
                  f"{len(values)} runs)")
        else:
            print(f"{mark}: never seen")
    first = np.array([r.get(MARKS[0], np.nan) for r in runs])
    for name, values in (("PySide6.QtWidgets", np.array(qt)), ("PySide6.QtWidgets + pyvista + pyvistaqt",
                                                                np.array(imports))):
        print(f"peer, importing {name}: median {np.median(values):.2f} s (min {values.min():.2f}, "
              f"max {values.max():.2f}); first paint / peer = {np.nanmedian(first) / np.median(values):.2f}")
    load = os.getloadavg()
    print(f"load (uptime): {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
