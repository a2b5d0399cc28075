"""Live recognition (issue 15): work per step, GUI stall and movement -> ranking latency.

    python benchmarks/bench_live_recognition.py compute [--scale 1 10] [--rounds 5]
    xvfb-run -a python benchmarks/bench_live_recognition.py gui [--switches 8] [--panel]

Both build (once, cached in a temp folder) a library of the demo performer's six classes, two 8 s clips per
class (mocap C3D -> virtual sensors, as ``tests/ui/test_live_recognition.py``).

``compute`` -- the ranking of one 0.5 s step on the demo device's samples, Qt-free:

* **SPRING** (this project, :class:`app.state.capture.recognizer.LiveRecognizer`): the 50 new device samples
  become 15 library frames, each advances every snippet's column once, then the ranking;
* **peer, brute-force window DTW**: the same snippets, subsequence DTW recomputed over the whole 3 s window
  (90 frames) at every step (the project's row kernel, :func:`app.core.dtw.excerpt.scan.last_row`), ranked the
  same way (best match per snippet starting in the window and ending in the last 0.1 s).

``--scale k`` repeats the library's documents k times (with noise) to show how the work grows.  Interleaved
rounds; medians and spread per step; the ratio peer / SPRING; and how often both put the same class on top
(SPRING keeps one optimal path per cell over the whole stream, the window DTW restarts at the window's start,
so a match whose best path starts before the window may score differently).

``gui`` -- the main window, the demo device, the library open, the "Live ranking" tab shown.  The demo device
performs a class, then another (``--switches`` times, through :meth:`VirtualDevice.perform` with the signals
made beforehand).  Measured: the event loop's largest gap and p99 (a 5 ms ``QTimer``'s intervals) with
recognition running in its worker, against two peers in the same run: no library open (no recognition), and
the same steps run on the GUI thread (what the worker avoids); per switch, the performed stream time until the
top class is the new one, and the wall time from the newest sample's arrival to the ranking's publication.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
CLASSES = ("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick")


def demo_library() -> Path:
    from app.io.demo_files import write_class_clips
    from app.io.library import index_folder

    root = Path(tempfile.gettempdir()) / "xmodal-bench-live"
    if (root / "lib" / "catalog.sqlite").exists():
        return root / "lib"
    write_class_clips(root / "clips", CLASSES, takes=2, first=1)
    index_folder(root / "clips", root / "lib")
    return root / "lib"


def load() -> str:
    return f"load {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min), {os.cpu_count()} CPUs"


# -- compute -------------------------------------------------------------------------------------------
def window_dtw_ranking(recognizer, window_frames: np.ndarray):
    """Peer: subsequence DTW of every snippet over the whole window, ranked as the recogniser does."""
    from app.core.dtw.excerpt.scan import last_row

    y = np.ascontiguousarray(window_frames.T)
    n, recent = y.shape[1], recognizer.recent
    best = {}
    for k, q in enumerate(recognizer.matcher_templates):
        cost, starts = last_row(q, y)
        tail = cost[n - recent:] / len(q)  # ends in the newest 0.1 s; a start anywhere in the window
        j = int(np.argmin(tail))
        label = recognizer.matcher.labels[k]
        if label not in best or tail[j] < best[label]:
            best[label] = float(tail[j])
    return sorted(best.items(), key=lambda item: (item[1], item[0]))


def scaled(collection, scale: int, rng):
    from app.io.library.library import FeatureCollection
    records, sequences = [], []
    for _ in range(scale):
        for record, sequence in zip(collection.records, collection.sequences):
            records.append(record)
            sequences.append(np.asarray(sequence) + rng.normal(scale=0.05, size=sequence.shape))
    return FeatureCollection(collection.feature_set, records, sequences, collection.rate)


def run_compute(args) -> None:
    from app.core.features.stream import StreamFeatures
    from app.core.placements import PAPER_SENSORS
    from app.io.library import MotionLibrary
    from app.io.mtx.signals import class_signals
    from app.state.capture.recognizer import LiveRecognizer

    library = MotionLibrary(demo_library())
    rate = 100.0
    performed = class_signals(["squat", "rotate_arms", "jumping_jack", "kick"], rate, 5)
    n = performed.n_frames
    print(f"compute: {n / rate:.0f} s of the demo device (squat, rotate_arms, jumping_jack, kick), set "
          f"{args.set}, {load()}")
    for scale in args.scale:
        collection = scaled(library.features(args.set), scale, np.random.default_rng(scale))
        spring_s, peer_s, agree, total = [], [], 0, 0
        for _round in range(args.rounds):
            recognizer = LiveRecognizer(collection, library.rate, rate, PAPER_SENSORS)
            recognizer.matcher_templates = [recognizer.matcher.flat[a:b] for a, b in
                                            zip(recognizer.matcher.offsets[:-1], recognizer.matcher.offsets[1:])]
            recognizer.feed(np.arange(2), performed.acc[:2], performed.quat[:2])  # compiled, warm
            peer_features = StreamFeatures(args.set, rate, library.rate)  # the peer's own, timed with it
            peer_features.push(np.arange(2), performed.acc[:2], performed.quat[:2])
            frames_seen = []
            for start in range(2, n - 50, 50):
                block = np.arange(start, start + 50), performed.acc[start:start + 50], performed.quat[start:start + 50]
                t0 = time.perf_counter()
                rankings = recognizer.feed(*block)
                spring_s.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                frames_seen.append(peer_features.push(*block))
                if recognizer.matcher.samples < recognizer.window or not rankings:
                    continue
                peer = window_dtw_ranking(recognizer, np.vstack(frames_seen)[-recognizer.window:])
                peer_s.append(time.perf_counter() - t0)
                total += 1
                agree += peer[0][0] == rankings[-1].top
        rows = recognizer.template_rows
        s_med, p_med = np.median(spring_s), np.median(peer_s)
        print(f"  scale {scale:3d}: {len(recognizer.snippets)} snippets, {rows} template frames x "
              f"{recognizer.matcher.d} features")
        print(f"    SPRING per 0.5 s step   median {1e3 * s_med:8.2f} ms  (p10 {1e3 * np.percentile(spring_s, 10):.2f},"
              f" p90 {1e3 * np.percentile(spring_s, 90):.2f}, n={len(spring_s)})")
        print(f"    window DTW per step     median {1e3 * p_med:8.2f} ms  (p10 {1e3 * np.percentile(peer_s, 10):.2f},"
              f" p90 {1e3 * np.percentile(peer_s, 90):.2f}, n={len(peer_s)})")
        print(f"    ratio window DTW / SPRING {p_med / s_med:.1f}x; same top class in {agree}/{total} steps; {load()}")


# -- gui -------------------------------------------------------------------------------------------------
def run_gui(args) -> None:
    from PySide6.QtCore import QSettings, QTimer
    from PySide6.QtWidgets import QApplication

    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, tempfile.mkdtemp())
    app = QApplication.instance() or QApplication([])
    from app.io.mtx.signals import class_signals
    from app.state.capture import recognition as rec
    from app.state.capture.device import DEMO_PORT
    from app.ui.window.main_window import MainWindow

    lib = demo_library()
    if args.panel:  # the capture panel alone: no 3D view rendering (in software under xvfb) beside it
        from app.state.retrieval.model import RetrievalState
        from app.state.retrieval.search import open_library
        from app.ui.capture.panel import CapturePanel
        retrieval_state = RetrievalState()
        window = capture = CapturePanel(retrieval=retrieval_state, out_root=Path(tempfile.mkdtemp()))
        window.resize(400, 620)

        def open_lib() -> None:
            retrieval_state.set_library(open_library(lib))
    else:
        window = MainWindow()
        window.resize(1280, 720)
        window.workspaces.switch("capture")
        capture = window.panels["capture"]

        def open_lib() -> None:
            window.panels["retrieval"].open_library(lib)
    window.show()
    capture.live_tabs.setCurrentWidget(capture.live_tabs.ranking_view)
    gaps: list[float] = []
    last = [time.perf_counter()]

    def beat() -> None:
        now = time.perf_counter()
        gaps.append(now - last[0])
        last[0] = now

    heart = QTimer()
    heart.setInterval(5)
    heart.timeout.connect(beat)

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            app.processEvents()
            time.sleep(0.001)

    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_button.click()
    while capture.state != "connected":
        spin(0.1)
    device, rate = capture.demo.device, capture.session.configuration.sample_rate_hz
    signals = {c: class_signals(c, rate, 5) for c in CLASSES}
    pairs = list(itertools.permutations(("squat", "rotate_arms", "jumping_jack", "kick"), 2))[:args.switches]

    def measure(seconds: float) -> tuple[float, float]:
        gaps.clear()
        last[0] = time.perf_counter()
        heart.start()
        spin(seconds)
        heart.stop()
        g = np.array(gaps[1:])
        return 1e3 * g.max(), 1e3 * np.percentile(g, 99)

    print(f"gui: {'the capture panel alone' if args.panel else '1280x720 main window'}, demo device at {rate:g} Hz, library {lib}; {load()}")
    device.perform(signals["walk"])
    base = measure(args.seconds)
    print(f"  no library (no recognition)     event-loop gap max {base[0]:6.1f} ms, p99 {base[1]:5.1f} ms")
    open_lib()
    while capture.live_tabs.recognition.recognizer is None:
        spin(0.1)
    if args.scale > 1:  # the library's documents k times (with noise): k times the work per step
        opened = capture.live_tabs.recognition.retrieval.library
        opened.collections = {fs: scaled(c, args.scale, np.random.default_rng(args.scale))
                              for fs, c in opened.collections.items()}
        capture.live_tabs.recognition.rebuild()
        while capture.live_tabs.recognition.recognizer is None:
            spin(0.1)
    print(f"  {len(capture.live_tabs.recognition.recognizer.snippets)} snippets, "
          f"{capture.live_tabs.recognition.recognizer.template_rows} template frames")
    published: list[tuple[float, object]] = []
    capture.live_tabs.state.subscribe(
        lambda event, value: published.append((time.monotonic(), value)) if event == "ranking" and value else None)
    worker = measure(args.seconds)
    print(f"  recognition in its worker       event-loop gap max {worker[0]:6.1f} ms, p99 {worker[1]:5.1f} ms; "
          f"{load()}")
    stream_lat, wall_lat, process_lat, missed = [], [], [], 0
    for a, b in pairs:
        device.perform(signals[a])
        spin(4.0)
        device.perform(signals[b])
        spin(0.05)
        switched = device.switched_at
        published.clear()
        spin(2.5)
        hit = next(((t, r) for t, r in published if r.counter >= switched and r.top == b), None)
        process_lat += [t - r.received for t, r in published if np.isfinite(r.received)]
        if hit is None:
            missed += 1
            newest = max((r.counter for _t, r in published), default=None)
            print(f"    {a} -> {b}: top class not {b} within 2.5 s ({len(published)} rankings, newest at sample "
                  f"{newest}, switch at {switched}, tops {[r.top for _t, r in published]})")
            continue
        stream_lat.append((hit[1].counter - switched) / rate)
        block = capture.session.buffer.snapshot()
        arrived = block.received[block.counter == switched]  # the first sample of the new movement
        wall_lat.append(hit[0] - float(arrived[0]) if len(arrived) else np.nan)
        print(f"    {a} -> {b}: {stream_lat[-1]:.2f} s of stream until {b} is on top; on screen "
              f"{wall_lat[-1]:.2f} s after its first sample arrived")
    lat = np.array(stream_lat + [np.inf] * missed)
    proc = 1e3 * np.array(process_lat)
    print(f"  movement -> top class (stream time): median {np.median(lat):.2f} s, max {lat.max():.2f} s (inf: never), "
          f"{(lat <= 1.0).sum()}/{len(pairs)} within 1 s, {missed} never within 2.5 s")
    wall = np.array(wall_lat)
    print(f"  movement -> top class published (wall, first sample of the movement arriving -> the ranking "
          f"published): median {np.nanmedian(wall):.2f} s, max {np.nanmax(wall):.2f} s")
    print(f"  newest sample -> ranking published (wall): median {np.median(proc):.0f} ms, p90 "
          f"{np.percentile(proc, 90):.0f} ms, max {proc.max():.0f} ms (n={len(proc)}); {load()}")
    # peer: the same steps on the GUI thread (the recogniser's timer stopped, one of ours calls the step)
    capture.live_tabs.recognition.timer.stop()
    recognizer, buffer = capture.live_tabs.recognition.recognizer, capture.session.buffer
    inline = QTimer()
    inline.setInterval(capture.live_tabs.recognition.timer.interval())  # the same polling as the worker
    inline.timeout.connect(lambda: capture.live_tabs.state.publish(rec.recognize_step(recognizer, buffer)))
    inline.start()
    gui_thread = measure(args.seconds)
    inline.stop()
    print(f"  peer: the steps on the GUI thread event-loop gap max {gui_thread[0]:6.1f} ms, p99 {gui_thread[1]:5.1f} ms;"
          f" {load()}")
    capture.disconnect_device()
    while capture.state != "idle":
        spin(0.1)
    if args.panel:
        capture.shutdown()
    window.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    compute = sub.add_parser("compute")
    compute.add_argument("--scale", type=int, nargs="+", default=[1, 10])
    compute.add_argument("--rounds", type=int, default=3)
    compute.add_argument("--set", default="a")
    gui = sub.add_parser("gui")
    gui.add_argument("--switches", type=int, default=8)
    gui.add_argument("--seconds", type=float, default=10.0)
    gui.add_argument("--scale", type=int, default=1, help="repeat the library's documents this many times")
    gui.add_argument("--panel", action="store_true", help="the capture panel alone, without the main window")
    args = parser.parse_args()
    run_compute(args) if args.what == "compute" else run_gui(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
