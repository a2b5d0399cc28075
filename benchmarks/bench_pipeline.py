"""Whole motion-core pipeline on a long real take, against ezc3d reading the file alone.

    python benchmarks/bench_pipeline.py [FILE.c3d] [--rounds 7]

Peer: ``ezc3d.c3d(path)`` (the C++ reader we build on).  Measured in the same run, interleaved, medians:
read (our reader: ezc3d + label matching + gap handling), virtual sensors (5 frames from markers,
Savitzky-Golay double differentiation, local accelerations, rates of turn), the three feature sets.
Prints frames per second and the pipeline's time as a ratio to ezc3d's read time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

DEFAULT = REPO.parent / "shared" / "data" / "hdm05" / "c3d" / "HDM_bd_05-01_01_120.c3d"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", type=Path, default=DEFAULT)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    if not args.file.exists():
        print(f"benchmark input missing: {args.file}", file=sys.stderr)
        return 2

    import ezc3d

    from app.core.features.pipeline import feature_matrix
    from app.core.virtual_sensors import virtual_sensors
    from app.io.c3d.file import read_c3d
    from app.io.placements import builtin_placements

    placements = builtin_placements("markers")
    timings = {"ezc3d read (peer)": [], "xmodal read": [], "virtual sensors": [], "features a+ahat+ghat": []}
    frames = 0
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        ezc3d.c3d(str(args.file))
        t1 = time.perf_counter()
        motion = read_c3d(args.file)
        t2 = time.perf_counter()
        sensors = virtual_sensors(motion, placements)
        t3 = time.perf_counter()
        for name in ("a", "ahat", "ghat"):
            feature_matrix(sensors, name)
        t4 = time.perf_counter()
        frames = motion.n_frames
        for key, value in zip(timings, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            timings[key].append(value)
    med = {k: statistics.median(v) for k, v in timings.items()}
    pipeline = med["xmodal read"] + med["virtual sensors"] + med["features a+ahat+ghat"]
    print(f"{args.file.name}: {frames} frames, {args.rounds} interleaved rounds, medians")
    for key, value in med.items():
        print(f"  {key:<24} {value * 1e3:8.1f} ms  {frames / value:12,.0f} frames/s")
    print(f"  {'pipeline total':<24} {pipeline * 1e3:8.1f} ms  {frames / pipeline:12,.0f} frames/s")
    print(f"  pipeline / ezc3d read = {pipeline / med['ezc3d read (peer)']:.2f}x "
          f"(read, virtual sensors and all three feature sets vs. reading the file with ezc3d alone)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
