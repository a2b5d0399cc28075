"""Live reconstruction in the window (issue 21): sample -> pose-on-screen latency and the event loop's stalls.

    xvfb-run -a -s "-screen 0 1280x720x24" python benchmarks/bench_live_reconstruction.py [window|view|startup]
        [--seconds 30] [--held-out tr] [--motion AMC] [--library FOLDER] [--screenshot PNG] [--profile]
        [--trace] [--recalibrate]

``window`` (default): the real main window at 1280x720, in the capture workspace, live plots and all.
``startup``: no window; the reconstruction's start-up with the no-similar-motion threshold calibrated (as on
every open before it was stored with the knowledge base) and stored, for the live child process and for the
reconstructor alone with each index (HNSW; scipy's kd-tree, what a build without hnswlib uses).
``view``: the same worker and drawing (:class:`app.ui.reconstruction.live.LiveReconstruction`) in a bare
3D view of that size and a Qt event loop, without the window's other live consumers (the scrolling plots,
the preview figure): what the reconstruction path itself costs.  The library: every HDM05 cut motion of the other actors (``--held-out``
actor left out, linked -- not copied -- into a folder under the user cache, so the knowledge base built
the first time is cached beside it), chosen with the window's own "Reconstruction library" service.  Connect
with the demo device at 100 Hz; the device performs the held-out actor's motion (its virtual sensors through
the MTx noise model, looped).  For ``--seconds`` of streaming:

* **latency**: for every pose drawn, from ``received`` of the sample that completed its frame (the moment it
  reached the session's buffer) to the end of the render that showed it (the render window's ``EndEvent``);
  the limits are the issue's: median <= 50 ms, p99 <= 100 ms;
* **event-loop stall**: a 5 ms ``QTimer`` on the GUI thread; a stall is how much later than 5 ms a tick came;
  limit p99 <= 50 ms;
* frames reconstructed per second (the device's 100 Hz is the target) and poses drawn per second.

Prints the figures against the limits with the machine's load, and the reconstruction's start-up (the child
process: knowledge base, index, threshold).  The device performs the motion through
:func:`~app.state.capture.reconstruction_truth.perform_motion`, so the true body is drawn beside the
reconstruction as a user sees it.  ``--screenshot`` saves the window at the end; ``--profile`` prints cProfile's
top functions on the GUI thread and the CPU seconds of each thread; ``--trace`` times every event, render and
garbage collection on the GUI thread and prints what ran before each tick of the stall clock later than 40 ms
(benchmarks/gui_trace.py; docs/reconstruction_output.md, *The event-loop stalls*); ``--recalibrate`` removes the stored
threshold first (the start-up as it was before the threshold was stored).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
LIMITS = {"median": 50.0, "p99": 100.0, "stall_p99": 50.0}


def shared_data() -> Path:
    return Path(os.environ.get("XMODAL_SHARED_DATA", REPO.parent / "shared" / "data"))


def held_out_library(actor: str) -> Path:
    """Links to every HDM05 cut motion not of ``actor`` (and the ASF folder) under the user cache."""
    from app.paths import cache_dir

    source = shared_data() / "hdm05"
    folder = cache_dir() / f"bench-reconstruction-without-{actor}"
    (folder / "asf").mkdir(parents=True, exist_ok=True)
    for asf in sorted((source / "asf").glob("*.asf")):
        link = folder / "asf" / asf.name
        if not link.exists():
            link.symlink_to(asf)
    for amc in sorted((source / "cut_amc").rglob("*.amc")):
        link = folder / "motions" / amc.parent.name / amc.name
        if amc.name.split("_")[1] != actor and not link.exists():
            link.parent.mkdir(parents=True, exist_ok=True)
            link.symlink_to(amc)
    return folder


def startup(library: Path, repeats: int = 3) -> int:
    """The live child process's start-up (spawn, imports, knowledge base, index, threshold) with the
    no-similar-motion threshold calibrated (as on every open before it was stored) and read from the store,
    alternated ``repeats`` times; and the reconstructor alone with scipy's kd-tree (a build without hnswlib),
    where the calibration's 1,000 searches cost most."""
    from dataclasses import replace

    from app.core.reconstruction.settings import ReconstructionSettings
    from app.io.reconstruction_calibration import calibrated_reconstructor, calibration_path
    from app.io.reconstruction_library import library_knowledge_base
    from app.state.capture.reconstruction_process import BLAS_THREADS, ReconstructionProcess

    kb, path = library_knowledge_base(library)
    blas = ", ".join(f"{n}={os.environ[n]}" for n in BLAS_THREADS if n in os.environ) or "1 thread (the default)"
    print(f"knowledge base {path.name}: {len(kb.motion_names)} motions, {kb.n_frames} frames; child BLAS: {blas}")
    default = ReconstructionSettings(sensors=kb.sensor_names)
    kdtree = replace(default, index_kind="kdtree")
    times: dict[str, list[float]] = {}
    for _ in range(repeats):
        for what in ("calibrated", "stored"):
            if what == "calibrated":
                calibration_path(path, default).unlink(missing_ok=True)
                calibration_path(path, kdtree).unlink(missing_ok=True)
            process = ReconstructionProcess(path, str(library), kb.sensor_names, kb.rate)
            times.setdefault(f"live child process ({default.index_kind} index), threshold {what}", []).append(
                process.startup_s)
            process.close()
            began = time.perf_counter()
            calibrated_reconstructor(kb, path, kdtree)
            times.setdefault(f"Reconstructor in process (kd-tree), threshold {what}", []).append(
                time.perf_counter() - began)
    for name, values in sorted(times.items()):
        print(f"{name:62s} min {min(values):6.2f} s, median {np.median(values):6.2f} s ({len(values)} runs)")
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} (1, 5, 15 min), "
          f"{os.cpu_count()} CPUs")
    return 0


def stored_before(library: Path) -> bool:
    """Whether the library's knowledge base already has its no-similar-motion threshold stored
    (``--recalibrate`` removes it first, to measure the start-up as it was: calibrated on every open)."""
    from app.io.reconstruction_calibration import SUFFIX
    from app.io.reconstruction_library import cache_folder

    stored = list(cache_folder(library).glob(f"*{SUFFIX}*.json"))
    if "--recalibrate" in sys.argv:
        for path in stored:
            path.unlink()
        return False
    return bool(stored)


def thread_cpu() -> dict[str, float]:
    """CPU seconds (user + system) of each thread of this process by name (Linux /proc; empty elsewhere)."""
    import threading

    found: dict[str, float] = {}
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    python_names = {str(t.native_id): t.name for t in threading.enumerate()}
    for task in Path("/proc/self/task").glob("*"):
        try:
            name = (task / "comm").read_text().strip()
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        found[f"{python_names.get(task.name, name)} ({task.name})"] = (int(fields[11]) + int(fields[12])) / tick
    return found


def print_profile(profiler, cpu1: dict, cpu0: dict, top: int = 25) -> None:
    """The GUI thread's most expensive functions (cumulative) and the CPU each thread used meanwhile."""
    import io
    import pstats

    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(top)
    print(out.getvalue())
    used = sorted(((cpu1[k] - cpu0.get(k, 0.0), k) for k in cpu1), reverse=True)
    print("CPU seconds per thread while measured: " + ", ".join(f"{k} {v:.2f}" for v, k in used if v > 0.05))


def bare_view(library: Path, width: int, height: int):
    """A 3D view alone with the window's live reconstruction, fed by the demo device (no panels, no plots)."""
    from app.io.mtx.session import device_id_text
    from app.state.capture.device import CaptureRequest, open_connection
    from app.state.capture.model import CaptureState
    from app.state.capture.reconstruction import ReconstructionState
    from app.ui.event_wait import wait_until
    from app.ui.reconstruction.live import LiveReconstruction
    from app.ui.session import Session
    from app.ui.view3d.view import View3D

    view = View3D(Session())
    view.resize(width, height)
    view.show()
    session, demo = open_connection(CaptureRequest(port=""), 5)
    mapping = demo.mapping()
    capture = CaptureState()
    capture.set_state("connecting")
    capture.set_state("connected")
    capture.set_connection(session, [mapping[device_id_text(d)] for d in session.info.device_ids])
    state = ReconstructionState()
    live = LiveReconstruction(capture, state, view)
    live.choose_library(str(library))
    wait_until(lambda: live.live is not None, 900)
    return view, live, session, demo, state, capture


def pane_draws(window, mode: str) -> tuple[int, int]:
    """Snapshots drawn so far by the window's Plots pane and by the capture panel's live plots."""
    if mode != "window":
        return 0, 0
    return window.live_plots.ticks, window.panels["capture"].plots.updates


def name_for_trace(trace, window, live, clock, mode: str) -> None:
    """Name the GUI thread's timers and the widgets that paint, for benchmarks/gui_trace.py's tables."""
    trace.name(clock, "the benchmark's 5 ms stall clock")
    trace.name(live.timer, "live reconstruction draw tick (LiveReconstruction.tick)")
    view3d = live.view3d
    trace.name(view3d.plotter.interactor, "3D view (RasterView.paintEvent: copies the last render)")
    trace.name(view3d.plotter.interactor.pacer.timer, "3D view's render pacer (VTK render + read-back)")
    trace.watch_render(view3d.plotter.render_window)
    trace.watch_gc()
    if mode != "window":
        return
    capture = window.panels["capture"]
    trace.name(window._garbage.timer, "pyqtgraph GarbageCollector tick (gc.collect on the GUI thread)")
    trace.name(capture.preview.timer, "capture preview tick (LivePreview.tick: counters, sample_live, plots)")
    trace.name(capture.preview.plots_timer, "capture panel's plots, half a preview tick later (setData)")
    trace.name(capture.live_tabs.recognition.timer, "live recognition tick")
    trace.name(capture.plots.graphics, "capture panel's live plots (pyqtgraph)")
    trace.name(window.plots.graphics, "window's Plots dock (pyqtgraph)")
    trace.name(window, "main window")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", nargs="?", choices=("window", "view", "startup"), default="window")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--held-out", default="tr")
    parser.add_argument("--motion", type=Path, help="AMC the demo device performs (default: a held-out actor's "
                                                    "rotateArmsBothBackward1Reps)")
    parser.add_argument("--library", type=Path, help="reconstruction library (default: HDM05 without the actor)")
    parser.add_argument("--screenshot", type=Path)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--recalibrate", action="store_true",
                        help="remove the stored threshold first (the start-up as before it was stored)")
    parser.add_argument("--profile", action="store_true",
                        help="also print cProfile's top functions on the GUI thread and CPU seconds per thread")
    parser.add_argument("--trace", action="store_true",
                        help="time every event, render and garbage collection on the GUI thread and print what "
                             "ran in the gaps before the ticks later than 40 ms (benchmarks/gui_trace.py)")
    args = parser.parse_args()
    if not (shared_data() / "hdm05").is_dir() and (args.library is None or args.motion is None):
        print(f"needs the HDM05 data in {shared_data()} (set XMODAL_SHARED_DATA) or --library and --motion")
        return 2

    if args.mode == "startup":
        return startup(args.library or held_out_library(args.held_out))

    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    from app.state.capture.device import DEMO_PORT
    from app.state.capture.reconstruction_truth import perform_motion
    from app.ui.event_wait import wait_until
    from app.ui.window.main_window import MainWindow

    library = args.library or held_out_library(args.held_out)
    motion = args.motion or next((shared_data() / "hdm05" / "cut_amc" / "rotateArmsBothBackward1Reps")
                                 .glob(f"HDM_{args.held_out}_*.amc"))
    threshold_stored = stored_before(library)
    if args.trace:
        from gui_trace import TracingApplication  # a sibling script module
        app = TracingApplication(sys.argv[:1])
    else:
        app = QApplication.instance() or QApplication(sys.argv[:1])
    width, height = (int(v) for v in args.size.split("x"))
    started = time.monotonic()
    if args.mode == "window":
        window = MainWindow()
        window.resize(width, height)
        window.show()
        wait_until(lambda: getattr(window, "composed", False), 120)
        window.workspaces.switch("capture")  # the capture panel beside the 3D view, as a user connecting sees it
        live, capture = window.panels["reconstruction"], window.panels["capture"]
        live.choose_library(str(library))
        capture.form.port_box.setCurrentText(DEMO_PORT)
        capture.connect_button.click()
        wait_until(lambda: capture.state == "connected", 60)
        session, demo, state = capture.session, capture.demo, window.reconstruction_state
        capture_model = window.capture_state
    else:
        window, live, session, demo, state, capture_model = bare_view(library, width, height)
    rate = session.configuration.sample_rate_hz
    capture_model.set_truth(perform_motion(demo, motion))  # the true body drawn beside the reconstruction
    wait_until(lambda: live.layer is not None and live.layer.shown > 0, 900)
    print(f"{args.mode}: library {library} ready {time.monotonic() - started:.1f} s after it was chosen "
          f"({live.live.description}); the demo device performs {motion.name} at {rate:g} Hz")
    print(f"reconstruction start-up (child process: knowledge base, index, no-similar-motion threshold "
          f"{'stored' if threshold_stored else 'calibrated and stored now'}): {live.live.startup_s:.1f} s")
    layer = live.layer

    ticks: list[float] = []
    clock = QTimer()
    clock.setInterval(5)
    clock.timeout.connect(lambda: ticks.append(time.perf_counter()))
    begin, published0, counter0 = time.monotonic(), state.published, live.live.last_counter
    trace = getattr(app, "trace", None)
    panes0 = pane_draws(window, args.mode)
    if trace is not None:
        name_for_trace(trace, window, live, clock, args.mode)
        trace.enabled = True
    clock.start()
    profiler, cpu0 = None, thread_cpu()
    if args.profile:
        import cProfile
        profiler = cProfile.Profile()
        profiler.enable()
    try:
        wait_until(lambda: time.monotonic() - begin >= args.seconds, args.seconds + 60)
    except RuntimeError:
        pass
    clock.stop()
    if trace is not None:
        trace.enabled = False
    if profiler is not None:
        profiler.disable()
        print_profile(profiler, thread_cpu(), cpu0)
    elif trace is not None:
        cpu1 = thread_cpu()
        used = sorted(((cpu1[k] - cpu0.get(k, 0.0), k) for k in cpu1), reverse=True)
        print("CPU seconds per thread while measured: " + ", ".join(f"{k} {v:.2f}" for v, k in used if v > 0.05)
              + f"; the GIL's switch interval {1e3 * sys.getswitchinterval():g} ms")
    end = time.monotonic()
    frames = live.live.last_counter - counter0
    drawn = [(pose, t) for pose, t in list(layer.rendered) if pose.received >= begin]
    latency = np.array([(t - pose.received) * 1e3 for pose, t in drawn])
    stalls = np.maximum(np.diff(np.array(ticks)) * 1e3 - 5.0, 0.0)
    confidence = np.array([pose.confidence for pose, _ in drawn])
    similar = np.array([pose.similar for pose, _ in drawn])
    if args.screenshot:
        args.screenshot.parent.mkdir(parents=True, exist_ok=True)
        window.grab().save(str(args.screenshot))
        print(f"screenshot: {args.screenshot} ({window.width()}x{window.height()})")
    if args.mode == "window":
        capture.disconnect_device()
        wait_until(lambda: capture.state == "idle", 60)
    else:
        live.shutdown()
        from app.state.capture.device import close_connection
        close_connection((session, demo))
    window.close()
    app.processEvents()

    seconds = end - begin
    print(f"\n{seconds:.1f} s streamed: {frames / seconds:.1f} frames/s reconstructed (device {rate:g} Hz), "
          f"{len(drawn) / seconds:.1f} poses/s drawn, mean confidence {confidence.mean():.2f}, "
          f"{100 * similar.mean():.0f} % of drawn poses similar")
    rows = [("latency sample -> pose on screen, median", np.median(latency), LIMITS["median"]),
            ("latency sample -> pose on screen, p99", np.percentile(latency, 99), LIMITS["p99"]),
            ("event-loop stall, p99", np.percentile(stalls, 99), LIMITS["stall_p99"])]
    for name, value, limit in rows:
        print(f"{name:45s} {value:7.1f} ms   limit {limit:5.0f} ms   {'ok' if value <= limit else 'OVER'}")
    print(f"(latency max {latency.max():.1f} ms over {len(latency)} poses; stall max {stalls.max():.1f} ms over "
          f"{len(stalls)} ticks)")
    worker = np.array([(pose.computed - pose.received) * 1e3 for pose, _ in drawn])
    gui = latency - worker
    print(f"(of the latency: sample -> pose computed (worker, pipe, child process) median {np.median(worker):.1f} ms, "
          f"p99 {np.percentile(worker, 99):.1f} ms; pose computed -> on screen (GUI timer, render) median "
          f"{np.median(gui):.1f} ms, p99 {np.percentile(gui, 99):.1f} ms)")
    if args.mode == "window":
        panes = [b - a for a, b in zip(panes0, pane_draws(window, args.mode))]
        print(f"plot panes drawn per second: the window's Plots {panes[0] / seconds:.1f}, the capture panel's "
              f"{panes[1] / seconds:.1f}")
    if trace is not None:
        print("\nWhat ran on the GUI thread (events of 0.5 ms or more; nested rows indented):")
        print(trace.summary(seconds))
        print("\n" + trace.stall_table(np.array(ticks), limit_ms=40.0))
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} (1, 5, 15 min), "
          f"{os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
