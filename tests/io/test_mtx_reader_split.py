"""The reader's raw sink on a port that splits frames anywhere (as a real USB-serial adapter does).

A recording that attaches to a running stream must get whole frames only, and
exactly the frames whose samples it collects, wherever the reads cut the
stream and wherever the attach and detach fall between reads.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import serial

from app.io.mtx.buffer import SampleBuffer
from app.io.mtx.reader import StreamReader
from app.io.mtx.sample_encoder import SampleEncoder
from app.io.mtx.signals import synthetic_signals
from app.io.xbus.constants import MID, OutputMode, OutputSettings
from app.io.xbus.mtdata_layout import MtDataLayout, mtdata_layout
from app.io.xbus.parser import XbusParser

N_DEVICES = 5


class SplittingPort:
    """A port that returns the stream in random pieces; runs ``actions[k]`` before the k-th read."""

    name = "/dev/ttyFAKE0"

    def __init__(self, pieces: list[bytes], actions: dict):
        self.pieces = pieces
        self.actions = actions
        self.reads = 0

    @property
    def in_waiting(self) -> int:
        return len(self.pieces[self.reads]) if self.reads < len(self.pieces) else 0

    def read(self, _n: int) -> bytes:
        if self.reads in self.actions:
            self.actions.pop(self.reads)()
        if self.reads >= len(self.pieces):
            raise serial.SerialException("device disconnected")  # the end of the script
        self.reads += 1
        return self.pieces[self.reads - 1]


def stream_of(n_frames: int, rng) -> tuple[bytes, MtDataLayout]:
    layout = mtdata_layout(OutputMode.CALIBRATED | OutputMode.ORIENTATION,
                           OutputSettings.TIMESTAMP_SAMPLE_COUNTER, n_devices=N_DEVICES)
    encoder = SampleEncoder(synthetic_signals(N_DEVICES, 300), layout)
    parts = []
    for _ in range(n_frames):
        parts.append(encoder.next()[1])
        if rng.random() < 0.02:
            parts.append(bytes(rng.integers(0, 256, int(rng.integers(1, 12)), dtype=np.uint8)))  # line noise
    return b"".join(parts), layout


def frames_in(log: bytes) -> tuple[int, int]:
    parser = XbusParser()
    messages = parser.feed(log)
    assert parser.pending == 0  # the log ends on a frame boundary
    return sum(m.mid == MID.MTDATA for m in messages), parser.stats.bytes_skipped


@pytest.mark.parametrize("seed", range(6))
def test_attached_sinks_get_exactly_the_frames_of_the_samples_they_collect(seed):
    rng = np.random.default_rng(seed)
    data, layout = stream_of(400, rng)
    cuts = np.sort(rng.choice(np.arange(1, len(data)), size=int(len(data) / rng.uniform(20, 400)), replace=False))
    pieces = [data[a:b] for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(data)])]
    buffer = SampleBuffer(N_DEVICES, collect=False)
    logs: list[bytearray] = []
    marks, collected = [], []

    calls: list[threading.Thread] = []

    def switch(attach: bool):
        def request():  # from the reader thread: queue the switch, it applies before the next read
            def call():
                if attach:
                    logs.append(bytearray())
                    marks.append(reader.attach(logs[-1].extend))
                else:
                    marks.append(reader.detach())
                    collected.append(buffer.drain())  # a new attach starts a new collection
            if calls:
                calls[-1].join(5)  # the previous switch was applied before an earlier read: let it finish
            calls.append(threading.Thread(target=call))
            calls[-1].start()
            while not reader._switches:
                time.sleep(0.001)
        return request

    points = np.sort(rng.choice(np.arange(1, len(pieces) - 1), size=4, replace=False))
    actions = {int(p): switch(k % 2 == 0) for k, p in enumerate(points)}  # attach, detach, attach, detach
    reader = StreamReader(SplittingPort(pieces, actions), layout, buffer, XbusParser())
    reader.start()
    reader.join(20)
    calls[-1].join(5)
    assert not reader.is_alive() and "went away" in reader.ended
    assert len(logs) == 2 and len(marks) == 4 and len(collected) == 2
    total = sum(len(log) for log in logs)
    assert 0 < total < len(data)
    counted = [frames_in(bytes(log))[0] for log in logs]
    for k in range(2):  # each take: the samples it collected are the frames its log holds, in order
        assert collected[k].n_samples == counted[k] == marks[2 * k + 1].samples - marks[2 * k].samples
        np.testing.assert_array_equal(np.diff(collected[k].counter), 1)
    assert collected[1].counter[0] > collected[0].counter[-1]
