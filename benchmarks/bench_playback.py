"""Playback benchmark of the desktop window (run under Xvfb or on a desktop).

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_playback.py \
        [FILE] [--seconds 10] [--size 1600x1000] [--rounds 3]

FILE defaults to ../shared/data/hdm05/c3d/HDM_bd_05-01_01_120.c3d (5,920 frames at
120 Hz).  Prints

* latency: time from ``session.set_frame`` until the views have taken the frame
  (synchronous slots: points written, a 3D render asked for, cursors moved), and
  until the screen is up to date (after the event loop ran: the 3D view rendered
  and painted, the plots painted), median and 95th percentile over ``--frames``
  frame changes per round;
* playback: ``--seconds`` of real playback at 1x: frames shown per second (the
  achieved render rate), frames dropped, and the drift, i.e. how far the frame
  shown at the end is from ``elapsed x rate`` (keeping to the clock means ~0);
* the peers, measured in the same run, rounds interleaved with the window's, on
  the same frames and at the 3D view's size: ``bare VTK``, an off-screen pyvista
  plotter drawing the same points (one point actor, ``points[:] = xyz``, one
  render and the read-back of its pixels per frame), the least a frame costs
  with this GL at this size; and ``QtInteractor``, pyvistaqt's ``QOpenGLWidget``
  in a window of that size doing the same and painting it (what the 3D view was
  before it rendered off screen: the window / peer ratios show what is left).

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

    run_loop(200)
    view = window.view3d.plotter.interactor
    vw, vh = view.width(), view.height()
    peers = {"bare VTK": BareVTK(doc.body.points, *view.device_size()),
             "QtInteractor": QtPeer(doc.body.points, vw, vh)}
    sync, painted, peer_ms = [], [], {name: [] for name in peers}
    frames = np.linspace(0, doc.n_frames - 1, args.frames).astype(int)
    for _round in range(args.rounds):  # interleaved: the window, then each peer, on the same frames
        window.activateWindow()
        run_loop(50)
        for frame in frames:
            start = time.perf_counter()
            session.set_frame(int(frame))
            sync.append(time.perf_counter() - start)
            app.processEvents()
            painted.append(time.perf_counter() - start)
        line = f"round {_round + 1}: window median {np.median(painted[-len(frames):]) * 1e3:.1f} ms"
        for name, peer in peers.items():
            peer_ms[name] += peer.run(frames, app)
            line += f", {name} {np.median(peer_ms[name][-len(frames):]) * 1e3:.1f} ms"
        print(line, flush=True)
    for peer in peers.values():
        peer.close()
    sync_ms, painted_ms = np.array(sync) * 1e3, np.array(painted) * 1e3
    print(f"latency, frame change -> scene updated, 3D render asked for, cursors moved: median "
          f"{np.median(sync_ms):.1f} ms, p95 {np.percentile(sync_ms, 95):.1f} ms")
    print(f"latency, frame change -> 3D rendered + plots painted: median {np.median(painted_ms):.1f} ms, "
          f"p95 {np.percentile(painted_ms, 95):.1f} ms (rounds: "
          + ", ".join(f"{np.median(r):.1f}" for r in np.array_split(painted_ms, args.rounds)) + " ms)")
    for name, times in peer_ms.items():
        times = np.array(times) * 1e3
        print(f"peer, {name} {vw}x{vh} with the same {doc.body.points.shape[1]} points: "
              f"median {np.median(times):.1f} ms, p95 {np.percentile(times, 95):.1f} ms; "
              f"window / peer = {np.median(painted_ms) / np.median(times):.2f}")

    session.set_frame(0)
    app.processEvents()
    renders = window.view3d.renders
    start = time.perf_counter()
    window.clock.play()
    run_loop(int(args.seconds * 1000))
    elapsed = time.perf_counter() - start
    shown, dropped, last = window.clock.ticks, window.clock.dropped, session.frame
    window.clock.pause()
    expected = elapsed * doc.rate  # from frame 0; a take shorter than --seconds wraps (loop) or stops at its end
    expected = expected % doc.n_frames if session.options["loop"] else min(expected, doc.n_frames - 1)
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


class BareVTK:
    """The least a frame costs with this GL: one off-screen point actor updated in place, rendered, read back."""

    def __init__(self, points: np.ndarray, width: int, height: int):
        import pyvista as pv
        from vtkmodules.vtkCommonCore import vtkUnsignedCharArray
        self.points = np.nan_to_num(points)
        self.plotter = pv.Plotter(off_screen=True, window_size=(width, height))
        self.plotter.render_window.SetMultiSamples(0)  # as the window (XMODAL_MSAA unset)
        self.plotter.set_background("white")
        self.cloud = pv.PolyData(self.points[0].copy())
        self.plotter.add_mesh(self.cloud, point_size=11, render_points_as_spheres=True)
        self.plotter.show(auto_close=False, interactive=False)
        self.plotter.reset_camera()
        self.pixels = vtkUnsignedCharArray()

    def run(self, frames, _app) -> list[float]:
        window, times = self.plotter.render_window, []
        width, height = window.GetSize()
        for frame in frames:
            start = time.perf_counter()
            self.cloud.points[:] = self.points[frame]
            self.cloud.GetPoints().Modified()
            window.Render()
            window.GetRGBACharPixelData(0, 0, width - 1, height - 1, 0, self.pixels)
            times.append(time.perf_counter() - start)
        return times

    def close(self) -> None:
        self.plotter.close()


class QtPeer:
    """pyvistaqt's ``QtInteractor`` (a ``QOpenGLWidget``) in its own window of the 3D view's size."""

    def __init__(self, points: np.ndarray, width: int, height: int):
        import pyvista as pv
        from pyvistaqt import QtInteractor
        self.points = np.nan_to_num(points)
        self.plotter = QtInteractor(auto_update=False, multi_samples=0)
        self.plotter.resize(width, height)
        self.cloud = pv.PolyData(self.points[0].copy())
        self.plotter.add_mesh(self.cloud, point_size=11, render_points_as_spheres=True)
        self.plotter.show()
        self.plotter.reset_camera()

    def run(self, frames, app) -> list[float]:
        times = []
        self.plotter.activateWindow()
        run_loop(50)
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
