"""Thread-safe buffer between the reader thread and its consumers (GUI, recorder).

The reader thread appends decoded batches; a GUI polling at 30-60 Hz calls
:meth:`SampleBuffer.snapshot` for the most recent samples, and the recorder
calls :meth:`SampleBuffer.drain` for everything since its last call.  One lock
guards both; appends and reads copy no more than the blocks they touch.
The reader appends small batches (often one sample), so the ring for
:meth:`snapshot` joins them into blocks of :data:`COALESCE` samples: a 30 Hz
snapshot of the last seconds then concatenates a handful of blocks, not
thousands.  While nobody records (a live preview) the buffer does not collect samples for
:meth:`drain`, so an hour of preview holds only the ``keep`` newest samples.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from app.io.xbus.mtdata import MtDataBatch

from .samples import CounterUnwrapper, SampleBlock, block_from_batch

COALESCE = 128  # samples per block of the snapshot ring


@dataclass(frozen=True)
class BufferStats:
    """Counts since the buffer was made.

    Attributes
    ----------
    samples : int
        Samples appended.
    dropped : int
        Samples missing by the sample counter.
    gaps : tuple of (int, int)
        ``(unwrapped counter before the gap, samples missing)``.
    """

    samples: int
    dropped: int
    gaps: tuple[tuple[int, int], ...]


class SampleBuffer:
    """Decoded samples of one session, safe to share between threads.

    Parameters
    ----------
    n_devices : int
        Motion Trackers per sample.
    keep : int
        Samples kept for :meth:`snapshot` (a ring; older ones are forgotten
        there but still delivered by :meth:`drain`).
    collect : bool
        Keep samples for :meth:`drain` (see :meth:`set_collecting`).
    """

    def __init__(self, n_devices: int, keep: int = 6000, collect: bool = True):
        self.n_devices = n_devices
        self.keep = keep
        self.collecting = collect
        self._lock = threading.Lock()
        self._recent: deque[SampleBlock] = deque()
        self._recent_count = 0
        self._pending: list[SampleBlock] = []
        self._unwrapper = CounterUnwrapper()
        self._samples = 0
        self._arrived = threading.Condition(self._lock)

    def append_batch(self, batch: MtDataBatch, received: float | None = None) -> SampleBlock:
        """Add a decoded batch (reader thread); returns the block stored."""
        raw = batch.sample_counter
        with self._lock:
            if raw is None:  # a device without sample counter: number the samples
                raw = (self._samples + np.arange(batch.n_samples)) % (1 << 16)
            counter = self._unwrapper.unwrap(raw)
            block = block_from_batch(batch, counter, time.monotonic() if received is None else received)
            if self.collecting:
                self._pending.append(block)
            if self._recent and self._recent[-1].n_samples < COALESCE:
                self._recent[-1] = SampleBlock.concat([self._recent[-1], block], self.n_devices)
            else:
                self._recent.append(block)
            self._recent_count += block.n_samples
            while self._recent and self._recent_count - self._recent[0].n_samples >= self.keep:
                self._recent_count -= self._recent.popleft().n_samples
            self._samples += block.n_samples
            self._arrived.notify_all()
        return block

    def snapshot(self, last: int | None = None) -> SampleBlock:
        """The most recent ``last`` samples (default: all kept), not removed."""
        with self._lock:
            if last is None:
                blocks = list(self._recent)
            else:  # only the newest blocks that hold ``last`` samples
                blocks, count = [], 0
                for block in reversed(self._recent):
                    if count >= last:
                        break
                    blocks.append(block)
                    count += block.n_samples
                blocks.reverse()
        block = SampleBlock.concat(blocks, self.n_devices)
        return block if last is None else block.tail(last)

    def drain(self) -> SampleBlock:
        """Every sample appended since the previous drain, in order."""
        with self._lock:
            pending, self._pending = self._pending, []
        return SampleBlock.concat(pending, self.n_devices)

    def set_collecting(self, collect: bool) -> None:
        """Start (forgetting anything not drained) or stop collecting samples for :meth:`drain`.

        Called by the reader thread between two batches, so a recording that
        attaches to a running stream gets exactly the samples after that point;
        after stopping, :meth:`drain` still returns what was collected before.
        """
        with self._lock:
            if collect and not self.collecting:
                self._pending = []
            self.collecting = collect

    def wait_for(self, samples: int, timeout: float) -> bool:
        """Block until ``samples`` samples have arrived in total or ``timeout`` s pass."""
        with self._arrived:
            return self._arrived.wait_for(lambda: self._samples >= samples, timeout)

    @property
    def stats(self) -> BufferStats:
        with self._lock:
            return BufferStats(self._samples, self._unwrapper.dropped, tuple(self._unwrapper.gaps))
