"""Playback benchmark of the desktop window (run under Xvfb or on a desktop).

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_playback.py \
        [FILE] [--seconds 10] [--size 1560x940]

FILE defaults to ../shared/data/hdm05/c3d/HDM_bd_05-01_01_120.c3d (5,920 frames at
120 Hz).  Prints

* latency: time from ``session.set_frame`` until the 3D view has rendered and the
  plot cursors moved (synchronous slots), and until the plots are painted too
  (after the event loop ran), median and 95th percentile over 200 frame changes;
* playback: ``--seconds`` of real playback at 1x: frames shown per second (the
  achieved render rate), frames dropped, and the drift, i.e. how far the frame
  shown at the end is from ``elapsed x rate`` (keeping to the clock means ~0).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

DEFAULT = ROOT.parent / "shared" / "data" / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d"


def run_loop(ms: int, condition=None) -> None:
    loop = QEventLoop()
    if condition is not None:
        poll = QTimer()
        poll.timeout.connect(lambda: loop.quit() if condition() else None)
        poll.start(10)
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", type=Path, default=DEFAULT)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--size", default="1560x940")
    args = parser.parse_args()
    if not args.file.exists():
        print(f"bench_playback: {args.file} not found", file=sys.stderr)
        return 2
    tmp = tempfile.mkdtemp(prefix="xmodal-bench-")
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, tmp)
    app = QApplication(sys.argv[:1])
    from app.ui.window.main_window import MainWindow
    window = MainWindow()
    width, height = (int(v) for v in args.size.split("x"))
    window.resize(width, height)
    window.show()
    session = window.session
    t0 = time.perf_counter()
    window.files.open(args.file)
    run_loop(120_000, lambda: session.document is not None and not window.files.loader.busy)
    doc = session.document
    print(f"file: {args.file.name}: {doc.n_frames} frames at {doc.rate:g} Hz, {len(doc.body.labels)} points; "
          f"opened in {time.perf_counter() - t0:.2f} s; window {width}x{height}, "
          f"platform {app.platformName()}")

    sync, painted = [], []
    frames = np.linspace(0, doc.n_frames - 1, 200).astype(int)
    for frame in frames:
        start = time.perf_counter()
        session.set_frame(int(frame))
        sync.append(time.perf_counter() - start)
        app.processEvents()
        painted.append(time.perf_counter() - start)
    sync_ms, painted_ms = np.array(sync) * 1e3, np.array(painted) * 1e3
    print(f"latency, frame change -> 3D rendered + cursors moved: median {np.median(sync_ms):.1f} ms, "
          f"p95 {np.percentile(sync_ms, 95):.1f} ms")
    print(f"latency, frame change -> 3D rendered + plots painted: median {np.median(painted_ms):.1f} ms, "
          f"p95 {np.percentile(painted_ms, 95):.1f} ms")

    session.set_frame(0)
    app.processEvents()
    renders = window.view3d.renders
    start = time.perf_counter()
    window.clock.play()
    run_loop(int(args.seconds * 1000))
    elapsed = time.perf_counter() - start
    shown, dropped, last = window.clock.ticks, window.clock.dropped, session.frame
    window.clock.pause()
    expected = elapsed * doc.rate
    print(f"playback {elapsed:.2f} s at 1x: {shown} frames shown = {shown / elapsed:.1f} per second "
          f"(data rate {doc.rate:g} Hz), {dropped} dropped ({dropped / max(shown + dropped, 1):.0%}), "
          f"3D renders {window.view3d.renders - renders}")
    print(f"drift: last frame shown {last}, clock says {expected:.1f}: {last - expected:+.1f} frames "
          f"({(last - expected) / doc.rate * 1e3:+.0f} ms)")
    window.close()
    return 0


if __name__ == "__main__":
    os.environ.setdefault("XMODAL_CACHE", tempfile.mkdtemp(prefix="xmodal-bench-cache-"))
    sys.exit(main())
