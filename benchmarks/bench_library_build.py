"""Building a library in the window against ``xmodal index`` on the same folder (run under Xvfb).

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_library_build.py \
        [FOLDER] [--rounds 2]

FOLDER defaults to ../shared/data/hdm05/cut_amc (287 HDM05 motions).  ``--cold`` gives every process an
empty numba cache of its own (a first start after installing: both compile every kernel).  Each round,
interleaved, indexes FOLDER into a fresh library twice: with ``python -m app index
FOLDER --out LIB --quiet`` (the peer) and in the window (``RetrievalPanel.build_library``
in a ``MainWindow``, in its own process too, so both pay the same start-up), and
prints wall times from the start of the indexing: for the window until the index is
written (the progress reaches the last file) and until the library is open and
searchable (feature sets prepared, search kernels warm), then the ratio window / CLI
of the medians, and the load.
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
DEFAULT = ROOT.parent / "shared" / "data" / "hdm05" / "cut_amc"

WINDOW_SCRIPT = r'''
import sys, time
from pathlib import Path
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication
QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, sys.argv[3])
app = QApplication(sys.argv[:1])
from app.ui.event_wait import wait_until
from app.ui.window.main_window import MainWindow
window = MainWindow()
window.show()
app.processEvents()
retrieval = window.panels["retrieval"]
marks = {}
def on_progress(done, total, message):
    if total and done >= total and "indexed" not in marks:
        marks["indexed"] = time.perf_counter()
retrieval.library_box.tasks.progress.connect(on_progress)
start = time.perf_counter()
retrieval.build_library(Path(sys.argv[1]), Path(sys.argv[2]))
wait_until(lambda: retrieval.opened is not None, 1800)
ready = time.perf_counter()
print(f"indexed {marks.get('indexed', ready) - start:.3f} ready {ready - start:.3f}", flush=True)
window.close()
'''


def _env(numba_cache: Path | None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    if numba_cache is not None:
        env["NUMBA_CACHE_DIR"] = str(numba_cache)
    return env


def cli_round(folder: Path, out: Path, numba_cache: Path | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "app", "index", str(folder), "--out", str(out), "--quiet"], cwd=ROOT,
                   check=True, stdout=subprocess.DEVNULL, env=_env(numba_cache))
    return time.perf_counter() - start


def window_round(folder: Path, out: Path, settings: Path, numba_cache: Path | None = None) -> tuple[float, float]:
    result = subprocess.run([sys.executable, "-c", WINDOW_SCRIPT, str(folder), str(out), str(settings)], cwd=ROOT,
                            check=True, capture_output=True, text=True, env=_env(numba_cache))
    words = result.stdout.split()
    return float(words[words.index("indexed") + 1]), float(words[words.index("ready") + 1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, default=DEFAULT)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--cold", action="store_true", help="an empty numba cache for every process")
    args = parser.parse_args()
    if not args.folder.is_dir():
        print(f"bench_library_build: {args.folder} not found", file=sys.stderr)
        return 2
    temp = Path(tempfile.mkdtemp(prefix="xmodal-bench-build-"))
    cli, indexed, ready = [], [], []
    for k in range(args.rounds):
        cold = (lambda name: temp / f"numba-{name}{k}") if args.cold else (lambda name: None)
        cli.append(cli_round(args.folder, temp / f"cli{k}", cold("cli")))
        a, b = window_round(args.folder, temp / f"win{k}", temp / f"settings{k}", cold("win"))
        indexed.append(a)
        ready.append(b)
        print(f"round {k + 1}: xmodal index {cli[-1]:.1f} s (process), window indexed {a:.1f} s, "
              f"searchable {b:.1f} s", flush=True)
    cli_m, idx_m, ready_m = np.median(cli), np.median(indexed), np.median(ready)
    print(f"xmodal index (whole process): median {cli_m:.1f} s; window: indexed {idx_m:.1f} s, "
          f"searchable {ready_m:.1f} s; window / CLI = {idx_m / cli_m:.2f} (indexed), {ready_m / cli_m:.2f} "
          f"(searchable)")
    load = os.getloadavg()
    print(f"load (uptime): {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
