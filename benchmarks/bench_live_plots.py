"""CPU of one repaint of each live plot pane (issue 21): the live look against the file's look.

    xvfb-run -a -s "-screen 0 1280x720x24" python benchmarks/bench_live_plots.py [--repeats 60]

The capture panel's :class:`~app.ui.capture.plots.LivePlots` (380x330) and the window's
:class:`~app.ui.plots.panel.PlotsPanel` following a stream (540x520) get a new 10 s window of five units at
100 Hz per repaint, as in the preview; each repaint is forced (``viewport().repaint()``) and its GUI-thread CPU
time taken (``time.thread_time``, so the machine's load changes it less than wall time).  The peer is the
file's look on the same panes: the pens 1.6 px wide and, in the window's pane, each curve cached as a pixmap
(what the panes drew live before issue 21's work).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def signals(k: int, n: int = 1001, d: int = 5, seed: int = 0):
    from app.state.capture.live_signals import LiveSignals

    rng = np.random.default_rng(seed + k)
    t = np.arange(n) / 100.0 - 10.0
    phase = t + 0.1 * k
    acc = np.stack([5 * np.sin(phase * (j + 1))[:, None] + rng.normal(0, 0.3, (n, d)) for j in range(3)], -1)
    theta = 30 + 10 * np.sin(3 * phase)[:, None] + rng.normal(0, 1, (n, d))
    return LiveSignals(t, acc, theta, theta + 2, theta - 5, theta + 1)


def measure(file_look: bool, repeats: int) -> dict[str, float]:
    import pyqtgraph as pg
    from PySide6.QtWidgets import QGraphicsItem, QWidget

    from app.ui.capture.plots import LivePlots
    from app.ui.plots.panel import PlotsPanel
    from app.ui.session import Session

    names = ["hip", "left lower arm", "right lower arm", "left lower leg", "right lower leg"]
    capture = LivePlots()
    capture.resize(380, 330)
    QWidget.show(capture)  # LivePlots.show draws signals
    capture.set_sensors(names)
    dock = PlotsPanel(Session())
    dock.resize(540, 520)
    dock.show()
    dock.live_curves.begin(names)
    if file_look:
        for curve in (*capture.acc_curves, capture.tilde_curve, capture.theta_curve):
            curve.setPen(pg.mkPen(curve.opts["pen"].color(), width=1.6))
        for curve in dock.curves.values():  # the file's look (app.ui.plots.grid) on the live curves
            pen = curve.opts["pen"]
            curve.setPen(pg.mkPen(pen.color(), width=1.6, style=pen.style()))
            curve.curve.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
    app = pg.mkQApp()
    for _ in range(10):
        app.processEvents()
    times: dict[str, list[float]] = {"capture panel's pane": [], "window's Plots pane": []}
    for k in range(repeats + 10):
        live = signals(k)
        began = time.thread_time()
        capture.show(live)
        capture.graphics.viewport().repaint()
        middle = time.thread_time()
        dock.live_curves.show(live)
        dock.graphics.viewport().repaint()
        ended = time.thread_time()
        app.processEvents()
        if k >= 10:
            times["capture panel's pane"].append(middle - began)
            times["window's Plots pane"].append(ended - middle)
    capture.close()
    dock.close()
    return {name: 1e3 * float(np.median(values)) for name, values in times.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=60)
    args = parser.parse_args()
    import pyqtgraph as pg

    pg.mkQApp()
    peer = measure(True, args.repeats)
    live = measure(False, args.repeats)
    for name in live:
        print(f"{name:22s} setData + repaint, CPU median {live[name]:6.2f} ms   file's look (peer) "
              f"{peer[name]:6.2f} ms   {peer[name] / live[name]:4.1f}x cheaper")
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} (1, 5, 15 min), "
          f"{os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
