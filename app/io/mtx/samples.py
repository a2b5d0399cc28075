"""Decoded MTData as plain arrays, sample-counter unwrapping, and the step to an InertialRecording.

A :class:`SampleBlock` holds n consecutive samples of D Motion Trackers in
the project's units (acc m/s², gyr rad/s, mag a.u., quat (w, x, y, z) sensor
-> global) with the unwrapped sample counter, so a GUI can plot it and the
recorder can export it without knowing the output mode the device used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.io.xbus.mtdata import MtDataBatch

COUNTER_MODULUS = 1 << 16


@dataclass(frozen=True, eq=False)
class SampleBlock:
    """n samples of D devices.

    Attributes
    ----------
    counter : (n,) int64
        Unwrapped sample counter (the first sample of a session keeps its
        16-bit value; a jump of more than one is a dropped sample).
    acc, gyr, mag : (n, D, 3) float
        m/s², rad/s, a.u.; NaN where the device does not send the field.
    quat : (n, D, 4) float
        (w, x, y, z), sensor -> global; NaN without orientation output.
    received : (n,) float
        ``time.monotonic()`` when each sample became available to readers, s.
    """

    counter: np.ndarray
    acc: np.ndarray
    gyr: np.ndarray
    mag: np.ndarray
    quat: np.ndarray
    received: np.ndarray

    @property
    def n_samples(self) -> int:
        return len(self.counter)

    @property
    def n_devices(self) -> int:
        return self.acc.shape[1]

    @staticmethod
    def empty(n_devices: int) -> "SampleBlock":
        return SampleBlock(np.zeros(0, np.int64), np.zeros((0, n_devices, 3)), np.zeros((0, n_devices, 3)),
                           np.zeros((0, n_devices, 3)), np.zeros((0, n_devices, 4)), np.zeros(0))

    @staticmethod
    def concat(blocks: Sequence["SampleBlock"], n_devices: int) -> "SampleBlock":
        """One block of all ``blocks`` in order (an empty block when there are none)."""
        if not blocks:
            return SampleBlock.empty(n_devices)
        if len(blocks) == 1:
            return blocks[0]
        return SampleBlock(*(np.concatenate([getattr(b, name) for b in blocks])
                             for name in ("counter", "acc", "gyr", "mag", "quat", "received")))

    def tail(self, n: int) -> "SampleBlock":
        """The last ``n`` samples."""
        start = max(0, self.n_samples - n)
        return SampleBlock(*(getattr(self, name)[start:]
                             for name in ("counter", "acc", "gyr", "mag", "quat", "received")))


class CounterUnwrapper:
    """Turns 16-bit sample counters into a running count and tallies the gaps.

    Attributes
    ----------
    dropped : int
        Samples missing by the counter so far.
    gaps : list of (int, int)
        ``(last unwrapped counter before the gap, samples missing)``, the first
        ``max_gaps`` gaps.
    """

    def __init__(self, max_gaps: int = 1000):
        self.dropped = 0
        self.gaps: list[tuple[int, int]] = []
        self.max_gaps = max_gaps
        self.duplicates = 0  # samples dropped by :meth:`unwrap_dedup` as repeated
        self._last: int | None = None

    def unwrap(self, raw: np.ndarray) -> np.ndarray:
        """(n,) uint16 counters -> (n,) int64 unwrapped, continuing the previous call."""
        raw = np.asarray(raw, dtype=np.int64)
        if raw.size == 0:
            return raw
        if self._last is None:
            self._last = int(raw[0]) - 1  # the first sample is never a gap
        previous = np.concatenate([[self._last % COUNTER_MODULUS], raw[:-1]])
        steps = (raw - previous) % COUNTER_MODULUS
        out = self._last + np.cumsum(steps)
        jumps = np.flatnonzero(steps > 1)
        for j in jumps:
            self.dropped += int(steps[j] - 1)
            if len(self.gaps) < self.max_gaps:
                self.gaps.append((int(out[j] - steps[j]), int(steps[j] - 1)))
        self._last = int(out[-1])
        return out


    def unwrap_dedup(self, raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`unwrap` for a log read back: a counter that repeats or jumps back (by more
        than half the 16-bit range forward) is a duplicated sample, not a wrap, so it is dropped
        and counted in ``duplicates`` instead of becoming ~65,000 "dropped" samples.

        Returns
        -------
        counter : (m,) int64
            Unwrapped counters of the samples kept.
        keep : (n,) bool
            False for the duplicates.
        """
        raw = np.asarray(raw, dtype=np.int64) % COUNTER_MODULUS
        keep = np.ones(raw.size, dtype=bool)
        out = np.empty(raw.size, dtype=np.int64)
        last = self._last
        for k, value in enumerate(raw.tolist()):
            if last is None:
                last = value - 1
            step = (value - last) % COUNTER_MODULUS
            if step == 0 or step > COUNTER_MODULUS // 2:
                keep[k] = False
                self.duplicates += 1
                continue
            if step > 1:
                self.dropped += step - 1
                if len(self.gaps) < self.max_gaps:
                    self.gaps.append((last, step - 1))
            last += step
            out[k] = last
        self._last = last
        return out[keep], keep


def block_from_batch(batch: MtDataBatch, counter: np.ndarray, received: float) -> SampleBlock:
    """The :class:`SampleBlock` of a decoded batch with its unwrapped ``counter``."""
    n, d = batch.n_samples, len(batch.devices)
    arrays = {name: np.full((n, d, width), np.nan) for name, width in
              (("acc", 3), ("gyr", 3), ("mag", 3), ("quat", 4))}
    for k, dev in enumerate(batch.devices):
        for name in ("acc", "gyr", "mag"):
            value = getattr(dev, name)
            if value is not None:
                arrays[name][:, k] = value
        quat = dev.orientation()
        if quat is not None:
            arrays["quat"][:, k] = quat
    return SampleBlock(np.asarray(counter, np.int64), received=np.full(n, float(received)), **arrays)


def recording_from_block(block: SampleBlock, *, rate: float, device_ids: Sequence[int],
                         names: Sequence[str], source: str, fmt: str = "xbus",
                         details: dict | None = None) -> InertialRecording:
    """An :class:`InertialRecording` on the full counter grid: samples missing by
    the counter are NaN rows (the MT Manager writer keeps them as such).

    Raises ValueError for an empty block (there is nothing to record).
    """
    if block.n_samples == 0:
        raise ValueError("no samples were received")
    first = int(block.counter[0])
    n = int(block.counter.max()) - first + 1
    rows = block.counter - first
    grid = np.arange(first, first + n, dtype=np.int64)
    tracks = []
    for k, (did, name) in enumerate(zip(device_ids, names)):
        signals = {}
        for field, width in (("acc", 3), ("gyr", 3), ("mag", 3), ("quat", 4)):
            values = np.full((n, width), np.nan)
            values[rows] = getattr(block, field)[:, k]
            signals[field] = values
        tracks.append(SensorTrack(name=name, counter=grid, device_id=f"{did:08X}", **signals))
    provenance = Provenance(source=source, format=fmt, details=dict(details or {}))
    return InertialRecording(tuple(tracks), rate, provenance)
