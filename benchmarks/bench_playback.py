"""Playback benchmark of the desktop window (run under Xvfb or on a desktop).

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_playback.py \
        [FILE] [--seconds 10] [--size 1600x1000] [--rounds 3]

FILE defaults to ../shared/data/hdm05/c3d/HDM_bd_05-01_01_120.c3d (5,920 frames at
120 Hz).  Prints

* latency: time from ``session.set_frame`` until the 3D view has rendered and the
  plot cursors moved (synchronous slots), and until the plots are painted too
  (after the event loop ran), median and 95th percentile over 200 frame changes;
* playback: ``--seconds`` of real playback at 1x: frames shown per second (the
  achieved render rate), frames dropped, and the drift, i.e. how far the frame
  shown at the end is from ``elapsed x rate`` (keeping to the clock means ~0);
* the peer: a bare pyvista ``QtInteractor`` of the same size drawing the same
  points (one point actor, ``points[:] = xyz`` and one render per frame), the
  least a frame change can cost with this GL, measured in the same run, rounds
  interleaved with the window's, and the ratio window / bare.

It ends with ``frame-to-screen median X ms, p95 Y ms, shown Z fps``: frame change
until the 3D view is rendered and the plots are painted, over every round, and
the frames shown per second during playback.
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
    parser.add_argument("--size", default="1600x1000")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds of window and bare-peer latency")
    parser.add_argument("--frames", type=int, default=200, help="frame changes per round")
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

    peer = BarePeer(doc.body.points, width, height)
    sync, painted, bare = [], [], []
    frames = np.linspace(0, doc.n_frames - 1, args.frames).astype(int)
    for _round in range(args.rounds):  # interleaved: the window, then the bare peer, on the same frames
        window.activateWindow()
        for frame in frames:
            start = time.perf_counter()
            session.set_frame(int(frame))
            sync.append(time.perf_counter() - start)
            app.processEvents()
            painted.append(time.perf_counter() - start)
        print(f"round {_round + 1}: window median {np.median(painted[-len(frames):]) * 1e3:.1f} ms", flush=True)
        bare += peer.run(frames, app)
    peer.close()
    sync_ms, painted_ms, bare_ms = np.array(sync) * 1e3, np.array(painted) * 1e3, np.array(bare) * 1e3
    print(f"latency, frame change -> 3D rendered + cursors moved: median {np.median(sync_ms):.1f} ms, "
          f"p95 {np.percentile(sync_ms, 95):.1f} ms")
    print(f"latency, frame change -> 3D rendered + plots painted: median {np.median(painted_ms):.1f} ms, "
          f"p95 {np.percentile(painted_ms, 95):.1f} ms (rounds: "
          + ", ".join(f"{np.median(r):.1f}" for r in np.array_split(painted_ms, args.rounds)) + " ms)")
    print(f"peer, bare pyvista QtInteractor {width}x{height} with the same {doc.body.points.shape[1]} points: "
          f"median {np.median(bare_ms):.1f} ms, p95 {np.percentile(bare_ms, 95):.1f} ms; "
          f"window / bare = {np.median(painted_ms) / np.median(bare_ms):.2f}")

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
    print(f"load (uptime): {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    print(f"frame-to-screen median {np.median(painted_ms):.1f} ms, p95 {np.percentile(painted_ms, 95):.1f} ms, "
          f"shown {shown / elapsed:.1f} fps")
    window.close()
    return 0


class BarePeer:
    """The least a frame change costs here: one pyvista point actor updated in place and rendered."""

    def __init__(self, points: np.ndarray, width: int, height: int):
        import pyvista as pv
        from pyvistaqt import QtInteractor
        self.points = np.nan_to_num(points)
        self.plotter = QtInteractor(auto_update=False)
        self.plotter.resize(width, height)
        self.cloud = pv.PolyData(self.points[0].copy())
        self.plotter.add_mesh(self.cloud, point_size=11, render_points_as_spheres=True)
        self.plotter.show()
        self.plotter.reset_camera()

    def run(self, frames, app) -> list[float]:
        times = []
        self.plotter.activateWindow()
        for frame in frames:
            start = time.perf_counter()
            self.cloud.points[:] = self.points[frame]
            self.cloud.GetPoints().Modified()
            self.plotter.render()
            app.processEvents()
            times.append(time.perf_counter() - start)
        return times

    def close(self) -> None:
        self.plotter.close()


if __name__ == "__main__":
    os.environ.setdefault("XMODAL_CACHE", tempfile.mkdtemp(prefix="xmodal-bench-cache-"))
    sys.exit(main())
