"""Replay speed of a long five-sensor raw log, as a ratio to real time.

    python benchmarks/bench_mtx_decode.py [--minutes 60] [--rate 120] [--sensors 5] [--export]

Writes a raw Xbus log (Configuration first) of an Xbus Master with five MTx (cal + quat, float32,
269-byte extended frames) made by the simulator's encoder, then times
:func:`app.io.mtx.replay.replay_log` (1 MB chunks through the streaming parser, batch decoding,
counter unwrapping, the InertialRecording on the counter grid).  Prints messages per second and
the recording's duration over the replay time.  ``--export`` also times the MT Manager exports.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def write_log(path: Path, minutes: float, rate: float, sensors: int) -> int:
    from app.io.mtx.rawlog import RawLogWriter
    from app.io.mtx.signals import synthetic_signals
    from app.io.mtx.simulator import VirtualDevice
    from app.io.xbus import messages as xm
    from app.io.xbus.configuration import encode_configuration
    from app.io.xbus.constants import period_for_rate
    from app.io.xbus.parser import XbusParser

    device = VirtualDevice(synthetic_signals(sensors, 6000, rate), baudrate=921600)
    device.period = period_for_rate(rate)
    for k in range(1, sensors + 1):
        for frame in (xm.set_output_mode(0x0006, k), xm.set_output_settings(0, k)):
            device.handle(XbusParser().feed(frame)[0], 0.0)
    device.handle(XbusParser().feed(xm.go_to_measurement())[0], 0.0)
    n = int(minutes * 60 * rate)
    with RawLogWriter(path, encode_configuration(device.configuration())) as log:
        for start in range(0, n, 6000):
            stop = min(n, start + 6000)
            log.write(b"".join(frame for _, frame in device.due_samples(stop / rate + 1e-9)))
    return n


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--rate", type=float, default=120.0)
    parser.add_argument("--sensors", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--export", action="store_true", help="also time the MT Manager exports")
    args = parser.parse_args()

    from app.io.mtx.replay import replay_log
    from app.io.xsens.writer import write_mtmanager

    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "long.xbus"
        t0 = time.perf_counter()
        n = write_log(log, args.minutes, args.rate, args.sensors)
        made = time.perf_counter() - t0
        size = log.stat().st_size
        times = []
        for _ in range(args.rounds):
            t0 = time.perf_counter()
            result = replay_log(log)
            times.append(time.perf_counter() - t0)
        assert result.report.samples == n and result.report.dropped == 0
        best, median = min(times), statistics.median(times)
        duration = n / args.rate
        print(f"log: {n} messages of {args.sensors} MTx at {args.rate:g} Hz = {duration / 60:.1f} min, "
              f"{size / 1e6:.0f} MB (made in {made:.1f} s)")
        print(f"replay: median {median:.2f} s (best {best:.2f} s) of {args.rounds}: "
              f"{n / median:,.0f} messages/s, {duration / median:,.0f}x real time")
        if args.export:
            t0 = time.perf_counter()
            write_mtmanager(result.recording, Path(tmp) / "out", stem="long")
            print(f"MT Manager exports of all {args.sensors} sensors: {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
