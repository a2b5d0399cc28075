"""Soak test of live capture: a simulated Xbus Master with five MTx through a pty into the recorder.

    python benchmarks/bench_mtx_soak.py [--seconds 60] [--rate 100] [--sensors 5]

The simulator (:class:`app.io.mtx.pty_server.PtySimulator`, a thread of this process) streams
cal + quat MTData paced against absolute deadlines; :class:`app.io.mtx.recorder.Recorder` opens the
pty with pyserial, finds the baud rate, raises it to 460800 bd, records the raw log and writes the
MT Manager exports.  Prints samples expected (written by the simulator) vs recorded, samples lost,
and the delay from the simulator's ``os.write`` of a message to its sample being in the
:class:`SampleBuffer` (median, p99, max), all with ``time.monotonic``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rate", type=float, default=100.0)
    parser.add_argument("--sensors", type=int, default=5)
    args = parser.parse_args()

    from app.io.mtx.pty_server import PtySimulator
    from app.io.mtx.recorder import Recorder
    from app.io.mtx.replay import replay_log
    from app.io.mtx.signals import synthetic_signals
    from app.io.mtx.simulator import VirtualDevice

    written: dict[int, float] = {}
    device = VirtualDevice(synthetic_signals(args.sensors, 3000, args.rate), baudrate=115200)
    with tempfile.TemporaryDirectory() as tmp, \
            PtySimulator(device, power_on=False, on_sample=lambda c, t: written.setdefault(c, t)) as sim:
        recorder = Recorder(sim.port, Path(tmp) / "soak", rate=args.rate, keep_samples=True)
        info = recorder.start()
        t0 = time.monotonic()
        while time.monotonic() - t0 < args.seconds:
            status = recorder.poll()
            time.sleep(0.25)
        result = recorder.stop()
        expected = sim.samples_written
        block = recorder.samples()
        replayed = replay_log(result.log).report.samples
    counters = block.counter % 65536
    delays = np.array([block.received[i] - written[c] for i, c in enumerate(counters) if c in written])
    lost = expected - block.n_samples
    print(f"{info.lines()[0]}")
    print(f"{args.seconds:g} s at {args.rate:g} Hz, {args.sensors} MTx: expected {expected} samples, "
          f"recorded {block.n_samples}, lost {lost}, dropped by counter {status.dropped}, "
          f"checksum errors {result.status.checksum_errors}, replayed from the raw log {replayed}")
    print(f"delay write -> available: median {np.median(delays) * 1e3:.2f} ms, "
          f"p99 {np.percentile(delays, 99) * 1e3:.2f} ms, max {delays.max() * 1e3:.2f} ms "
          f"({len(delays)} samples)")
    return 0 if lost == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
