"""How long Recorder.poll holds its caller (the GUI thread in the live preview) with the exports written
by the recorder's writer thread, against the peer: the same poll writing the export rows itself (before issue 20).

Five simulated MTx at 100 Hz, a poll every 33 ms (the preview's 30 Hz tick), ``--seconds`` per variant.
Prints the median, p99 and max of the time one poll takes on the calling thread.

    PYTHONPATH=$PWD python benchmarks/bench_recorder_poll.py --seconds 10
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from app.io.mtx import block_writer
from app.io.mtx.recorder import Recorder
from app.io.mtx.protocol_xmodalsim import serve
from app.io.mtx.signals import load_signals
from app.io.mtx.simulator import VirtualDevice


class InlineWriter:
    """The peer: writes on the thread that puts (what poll did before the writer thread)."""

    def __init__(self, write, name=""):
        self._write, self.error = write, None

    def put(self, item):
        self._write(item)

    def wait(self):
        pass

    def close(self):
        pass


def run(seconds: float, out: Path) -> np.ndarray:
    signals = load_signals(None, 100.0, 5)
    sim = serve(VirtualDevice(signals, xbus_master=True))  # the demo device's in-process simulator
    try:
        recorder = Recorder(sim.port, out, rate=100.0)
        recorder.start()
        times = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            t0 = time.perf_counter()
            recorder.poll()
            times.append(time.perf_counter() - t0)
            time.sleep(1 / 30)
        result = recorder.stop()
    finally:
        sim.stop()
    assert len(result.exports) == 5, result.lines()
    return 1e3 * np.array(times[3:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        threaded = run(args.seconds, Path(tmp) / "threaded")
        real = block_writer.BlockWriter
        import app.io.mtx.recorder as recorder_module
        recorder_module.BlockWriter = InlineWriter
        try:
            inline = run(args.seconds, Path(tmp) / "inline")
        finally:
            recorder_module.BlockWriter = real
    for name, t in (("writer thread (now)", threaded), ("peer: rows written in poll", inline)):
        print(f"{name:28s} poll on the caller's thread: median {np.median(t):6.2f} ms, "
              f"p99 {np.percentile(t, 99):6.2f} ms, max {t.max():6.2f} ms ({len(t)} polls)")


if __name__ == "__main__":
    main()
