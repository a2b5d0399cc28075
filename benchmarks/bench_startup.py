"""Start-up of the desktop window: from starting ``python -m app`` to the first paint, and to the data shown.

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_startup.py [--rounds 5]

Runs ``python -m app`` (the demo data) with ``XMODAL_STARTUP_REPORT=1``, which makes
the window print when it is first painted, when the 3D view is, and when the
files are loaded and shown; the time is wall time since the process was started
(interpreter start and imports included).  The peer, in the same run, rounds
interleaved: ``python -c "import PySide6.QtWidgets, pyvista, pyvistaqt"``, what any
window of this stack pays before it can paint.  Prints medians, spread and the load.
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
MARKS = ("first paint of the window", "first paint of the 3D view", "files loaded and shown")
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


def one_import_run() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import PySide6.QtWidgets, pyvista, pyvistaqt"], check=True, cwd=ROOT)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    runs, imports = [], []
    for _ in range(args.rounds):
        runs.append(one_window_run())
        imports.append(one_import_run())
    for mark in MARKS:
        values = np.array([r[mark] for r in runs if mark in r])
        if len(values):
            print(f"{mark}: median {np.median(values):.2f} s (min {values.min():.2f}, max {values.max():.2f}, "
                  f"{len(values)} runs)")
        else:
            print(f"{mark}: never seen")
    imports = np.array(imports)
    first = np.array([r.get(MARKS[0], np.nan) for r in runs])
    print(f"peer, importing PySide6.QtWidgets + pyvista + pyvistaqt: median {np.median(imports):.2f} s; "
          f"first paint / peer = {np.nanmedian(first) / np.median(imports):.2f}")
    load = os.getloadavg()
    print(f"load (uptime): {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
