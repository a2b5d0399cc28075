"""Live recognition on a real inertial recording: the Neura Sparse walk (Xsens MTw) replayed as a device.

The walk's pelvis and shank units (``resources/devices/neura_sparse.toml``; the take has no forearm units) are
levelled by their mean gravity (``app/core/retrieval/calibration.py``) and ranked against a library's classes by
:class:`app.state.capture.recognizer.LiveRecognizer` on the three columns they have, the last 3 s every 0.5 s.
The take is 25 s: standing still, walking from 11.19 s to 20.74 s (the dataset's ``data-list.csv``), standing.

``leaders`` -- the recording's samples fed straight to the recogniser (no device, as fast as computed), for every
library x feature set x levelling: which classes lead the running ranking in the walking steps (the steps whose
3 s window ends at least 0.5 s into the walk and no later than its end) and in the standing steps, how often
(per 0.5 s update), and how often a locomotion class (walk, jog, sneak, hop) leads or is among the three best.

``live`` -- the same take through the device path (:class:`app.state.capture.replay.ReplayDevice`: the Xbus
Master simulator on an ``xmodalsim://`` URL, the session's reader thread, the buffer), in real time
(``--speed``), polled every ``--poll`` s as the window does (100 ms): per update, the latency from the arrival of
the sample that completes its 0.5 s of data to the ranking being computed (median, p99, max), the compute time per
poll, the process's CPU share, and whether the rankings equal those of ``leaders`` (none lost or reordered).

Libraries: the 287-document HDM05 cut_amc library (``--hdm05``; no plain walking class) and the demo library of
``bench_live_recognition.py`` (the demo performer, 6 classes x 2 clips, with a walk class).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
LOCOMOTION = {"walk", "jogLeftCircle4StepsRstart", "sneak2StepsLStart", "hopBothLegs1hops"}
WALK = Path(os.environ.get("XMODAL_SHARED_DATA", REPO.parent / "shared" / "data")) / "xsens" / "neura_sparse_walk"


def load() -> str:
    """``uptime``'s load averages (1, 5, 15 min)."""
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip().split("load average: ")[-1]


def cpu() -> str:
    model = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
                 "unknown CPU")
    return f"{model}, {os.cpu_count()} CPUs"


def libraries(args):
    from bench_live_recognition import demo_library
    from app.io.library import MotionLibrary
    out = {"demo": MotionLibrary(demo_library())}
    if args.hdm05 and Path(args.hdm05, "catalog.sqlite").exists():
        out["hdm05"] = MotionLibrary(args.hdm05)
    else:
        print(f"no HDM05 library at {args.hdm05}: only the demo library")
    return out


def feed_all(recognizer, signals, chunk: int = 10):
    """The recording's samples straight into the recogniser, ``chunk`` at a time (the device's blocks)."""
    rankings = []
    for s in range(0, signals.n_frames, chunk):
        c = np.arange(s, min(s + chunk, signals.n_frames))
        rankings += recognizer.feed(c, signals.acc[c], signals.quat[c])
    return rankings


def tally(rankings, start_s: float, end_s: float, label: str) -> str:
    steps = [r for r in rankings if start_s <= r.stream_s <= end_s]
    if not steps:
        return f"    {label}: no steps"
    tops = Counter(r.top for r in steps)
    leaders = ", ".join(f"{c} {n} ({100 * n / len(steps):.0f} %)" for c, n in tops.most_common(4))
    loco = sum(r.top in LOCOMOTION for r in steps)
    top3 = sum(any(c in LOCOMOTION for c, _ in r.classes[:3]) for r in steps)
    return (f"    {label} ({len(steps)} updates): {leaders}; locomotion on top {loco}/{len(steps)}, "
            f"among the 3 best {top3}/{len(steps)}")


def run_leaders(args, libs, walk) -> None:
    from app.io.mtx.signals import recording_signals
    from app.state.capture.recognizer import LiveRecognizer
    mapping = neura_mapping()
    print(f"leaders: the walk fed straight to the recogniser; walking steps end in [{walk[0] + 0.5:.2f}, "
          f"{walk[1]:.2f}] s, standing steps before {walk[0]:.2f} s or from {walk[1] + 3:.2f} s; load {load()}")
    for level in args.level:
        signals = recording_signals(WALK, mapping=mapping, level_s=level)
        how = "the whole take" if level == 0 else f"the first {level:g} s (standing)"
        for name, library in libs.items():
            for fs in args.sets:
                recognizer = LiveRecognizer(library.features(fs), library.rate, signals.rate, signals.names)
                rankings = feed_all(recognizer, signals)
                print(f"  {name} ({len(library.features(fs))} documents, {len(recognizer.snippets)} snippets), "
                      f"set {fs}, {recognizer.matcher.d} columns ({', '.join(signals.names)}), levelled on {how}")
                print(tally(rankings, walk[0] + 0.5, walk[1], "walking"))
                first = next((r.stream_s for r in rankings if r.stream_s >= walk[0] and r.top in LOCOMOTION), None)
                print(f"    walk onset ({walk[0]:.2f} s) -> a locomotion class on top: "
                      + (f"{first - walk[0]:.2f} s of stream" if first is not None else "never"))
                standing = [r for r in rankings if r.stream_s < walk[0] or r.stream_s >= walk[1] + 3]
                print(tally(standing, 0, np.inf, "standing"))


def neura_mapping():
    from app.io.xsens.trial import load_device_mapping
    return load_device_mapping(REPO / "resources" / "devices" / "neura_sparse.toml")


def neura_rate() -> float:
    from app.io.xsens.trial import read_xsens_trial
    return read_xsens_trial(WALK, neura_mapping()).rate


def run_live(args, libs, walk) -> None:
    from app.io.mtx.signals import recording_signals
    from app.state.capture import device as dev
    from app.state.capture.recognition import prepare
    from app.state.capture.recognizer import LiveRecognizer, RecognitionSettings
    from app.state.capture.replay import ReplayDevice, replay_step

    print(f"live: the walk replayed through xmodalsim:// at {args.speed:g}x real time, polled every "
          f"{1e3 * args.poll:.0f} ms; levelled on the whole take; load {load()}")
    signals = recording_signals(WALK, mapping=neura_mapping(), level_s=0)
    for name, library in libs.items():
        for fs in args.live_sets:
            collection = library.features(fs)
            direct = feed_all(LiveRecognizer(collection, library.rate, signals.rate, signals.names), signals)
            replay = ReplayDevice(WALK, mapping=neura_mapping(), level_s=0, speed=args.speed)
            session = dev.connect(dev.CaptureRequest(replay.port, None, None, replay.device_rate))
            try:
                places = [replay.mapping()[f"{d:08X}"] for d in session.info.device_ids]
                recognizer = prepare(collection, library.rate, replay.rate, places, RecognitionSettings())
                first = replay.start_pass(session.buffer)
                rankings, ranked_at, compute, done = [], [], [], False
                wall0, cpu0 = time.monotonic(), time.process_time()
                while not done:
                    time.sleep(args.poll)
                    t0 = time.monotonic()
                    new, done = replay_step(recognizer, session.buffer, first, replay.n_frames)
                    t1 = time.monotonic()
                    compute.append((t1 - t0, bool(new)))
                    rankings += new
                    ranked_at += [t1] * len(new)
                wall, used = time.monotonic() - wall0, time.process_time() - cpu0
                block = session.buffer.snapshot()
            finally:
                session.close()
                replay.stop()
            arrived = dict(zip(block.counter.tolist(), block.received.tolist()))
            # the sample that completes a step: the first at or after the step's newest library frame
            ends = [first + int(np.ceil(r.stream_s * replay.rate - 1e-9)) for r in rankings]
            latency = np.array([t - arrived[e] for t, e in zip(ranked_at, ends) if e in arrived])
            # the device sends float32 (MTData): the order of the classes must match, the scores to float32 noise
            same = sum([c for c, _ in a.classes] == [c for c, _ in b.classes] for a, b in zip(rankings, direct))
            drift = max((abs(x - y) / y for a, b in zip(rankings, direct)
                         for (_, x), (_, y) in zip(sorted(a.classes), sorted(b.classes))), default=np.nan)
            ms = 1e3 * latency
            stepped = [t for t, ranked in compute if ranked]
            idle = [t for t, ranked in compute if not ranked] or [np.nan]
            print(f"  {name}, set {fs}: {len(rankings)} updates ({len(direct)} fed directly, {same} in the same "
                  f"order, scores within {drift:.1e}); "
                  f"data end -> ranking median {np.median(ms):.0f} ms, p99 {np.percentile(ms, 99):.0f} ms, max "
                  f"{ms.max():.0f} ms (n={len(ms)}); compute per poll completing a step median "
                  f"{1e3 * np.median(stepped):.1f} ms, max {1e3 * max(stepped):.1f} ms, other polls median "
                  f"{1e3 * np.median(idle):.1f} ms; process CPU {100 * used / wall:.0f} % of one core over "
                  f"{wall:.1f} s; load {load()}")
            print(tally(rankings, walk[0] + 0.5, walk[1], "walking"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", nargs="*", help="leaders, live (default: both)")
    parser.add_argument("--hdm05", default="/work/lib-hdm05", help="HDM05 cut_amc library (xmodal index)")
    parser.add_argument("--sets", nargs="+", default=["a", "ahat", "ghat"])
    parser.add_argument("--level", type=float, nargs="+", default=[0.0, 10.0],
                        help="levelling seconds (0: the whole take)")
    parser.add_argument("--live-sets", nargs="+", default=["a", "ahat"], help="feature sets replayed in real time")
    parser.add_argument("--speed", type=float, default=1.0)
    parser.add_argument("--poll", type=float, default=0.1, help="seconds between polls (the window and "
                                                                 "xmodal recognize: 0.1)")
    args = parser.parse_args()
    args.what = args.what or ["leaders", "live"]
    if set(args.what) - {"leaders", "live"}:
        parser.error(f"unknown part {sorted(set(args.what) - {'leaders', 'live'})[0]!r}: choose leaders or live")
    if not WALK.is_dir():
        print(f"no Neura walk at {WALK}")
        return 2
    from app.experiments.validation.real_data import walking_window
    frames = walking_window(WALK)
    rate = neura_rate()
    walk = (frames.start / rate, frames.stop / rate)
    print(f"CPU: {cpu()}; load {load()}")
    libs = libraries(args)
    if "leaders" in args.what:
        run_leaders(args, libs, walk)
    if "live" in args.what:
        run_live(args, libs, walk)
    return 0


if __name__ == "__main__":
    sys.exit(main())
