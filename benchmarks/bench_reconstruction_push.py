"""Where one live reconstruction step goes: per-stage times of ``Reconstructor.push`` and of ``advance`` (issue 21).

    python benchmarks/bench_reconstruction_push.py [--held-out tr] [--motion AMC] [--frames 800]

The knowledge base is the live benchmark's (``bench_live_reconstruction.py``): every HDM05 cut motion of the actors
other than ``--held-out`` (its cached knowledge base is reused).  The input: the held-out actor's motion (default
rotateArmsBothBackward1Reps) through the MTx noise model, looped to ``--frames`` frames, at 100 Hz.  Printed: median
and p99 (ms, wall clock) per stage -- features and window, index query, lazy successors, graph update, blend,
refinement, low-pass, root -- then a whole ``push`` and a whole ``advance`` (the step a queued frame that will not be
drawn gets), against the 10 ms between device frames, with the machine's load.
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
sys.path.insert(0, str(REPO / "benchmarks"))
FRAME_MS = 10.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--held-out", default="tr")
    parser.add_argument("--motion", type=Path)
    parser.add_argument("--frames", type=int, default=800)
    args = parser.parse_args()
    from bench_live_reconstruction import held_out_library, shared_data
    if not (shared_data() / "hdm05").is_dir():
        print(f"needs the HDM05 data in {shared_data()} (set XMODAL_SHARED_DATA)")
        return 2
    from app.core.reconstruction import Reconstructor, SensorFrame
    from app.core.reconstruction.sensor_features import frame_features
    from app.core.reconstruction.synthesis import blend
    from app.io.mtx.signals import load_signals
    from app.io.reconstruction_library import library_knowledge_base

    kb, _ = library_knowledge_base(held_out_library(args.held_out))
    rec = Reconstructor(kb)
    motion = args.motion or next((shared_data() / "hdm05" / "cut_amc" / "rotateArmsBothBackward1Reps")
                                 .glob(f"HDM_{args.held_out}_*.amc"))
    sig = load_signals(str(motion), kb.rate, 5)
    loops = -(-args.frames // sig.n_frames)
    acc, quat = np.concatenate([sig.acc] * loops), np.concatenate([sig.quat] * loops)
    frames = [SensorFrame(tuple(sig.names), acc[t], quat[t]) for t in range(args.frames)]
    print(f"knowledge base: {len(kb.motion_names)} motions, {kb.n_frames} frames ({rec.index.kind} index); input "
          f"{motion.name} looped to {args.frames} frames")
    names = ("features + window", "index query", "lazy successors", "graph update", "blend", "refinement",
             "low-pass", "root travel")
    stages, s, pc = [], rec.settings, time.perf_counter
    rec.reset()
    for frame in frames:  # the stages of Reconstructor._step, timed one by one (the same calls)
        t = [pc()]
        a, q, _ = rec._inputs(frame)
        feats = frame_features(a[None], q[None], rec.reference)[0]
        vector = rec.window.push(feats)
        t.append(pc())
        dist, rows = rec.index.query(vector, s.k)
        t.append(pc())
        lazy = rec.graph.lazy_rows()
        lazy_dist = rec.index.distances(vector, lazy)
        t.append(pc())
        state = rec.graph.update(np.concatenate([rows, lazy]), np.concatenate([dist, lazy_dist]))
        best, weights = rec._best(state)
        t.append(pc())
        pose = blend(kb, best, weights, rec.units[rec.reference])
        t.append(pc())
        measured = (feats * rec.scaling.channels)[..., rec.scaling.used_channels].reshape(-1)
        pose = rec.refiner.refine(kb, best, weights, pose, measured)
        t.append(pc())
        pose = rec._smoothed(pose)
        t.append(pc())
        rec._travel(q[rec.reference], pose.reference_yaw, pose.velocity)
        t.append(pc())
        stages.append(np.diff(t) * 1e3)
    stages = np.array(stages[30:])
    for name, column in zip(names, stages.T):
        print(f"{name:22s} median {np.median(column):6.2f} ms   p99 {np.percentile(column, 99):6.2f} ms")
    for what, step in (("push", rec.push), ("advance", rec.advance)):
        rec.reset()
        times = []
        for frame in frames:
            t0 = pc()
            step(frame)
            times.append((pc() - t0) * 1e3)
        times = np.array(times[30:])
        print(f"whole {what:16s} median {np.median(times):6.2f} ms   p99 {np.percentile(times, 99):6.2f} ms   "
              f"(device frame: {FRAME_MS:.0f} ms)")
    print(f"load: {' '.join(f'{v:.2f}' for v in os.getloadavg())} (1, 5, 15 min), {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
