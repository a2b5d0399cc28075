"""Replay of MTData2 streams (current MTi devices): the messages describe themselves.

An MTData2 message (MID 0x36) is a list of self-describing packets (data id,
size, value), so unlike MTx MTData it needs no Configuration message to be
read: a log of MTData2 alone replays.  Each message is one sample of one
device; this module collects the packets xmodal uses (PacketCounter,
SampleTimeFine, Acceleration, RateOfTurn, MagneticField, Quaternion) and
makes one :class:`~app.core.inertial.SensorTrack` of them.  The rate comes
from SampleTimeFine (10 kHz ticks) per counter step, the way MT Manager
derives it.
"""

from __future__ import annotations

import numpy as np

from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.io.xbus.errors import XbusProtocolError
from app.io.xbus.mtdata2 import decode_mtdata2

from .samples import CounterUnwrapper

TICKS_PER_S = 10_000.0
_FIELDS = {"Acceleration": ("acc", 3), "RateOfTurn": ("gyr", 3), "MagneticField": ("mag", 3),
           "Quaternion": ("quat", 4)}


class Mtdata2Collector:
    """Accumulates MTData2 payloads of one device; :meth:`recording` at the end."""

    def __init__(self):
        self.rows: list[dict] = []
        self.undecodable = 0

    def add(self, payload: bytes) -> None:
        try:
            packets = decode_mtdata2(payload)
        except (XbusProtocolError, ValueError):
            self.undecodable += 1
            return
        row = {}
        for packet in packets:
            if packet.name == "PacketCounter":
                row["counter"] = int(packet.value)
            elif packet.name == "SampleTimeFine":
                row["stf"] = int(packet.value)
            elif packet.name in _FIELDS:
                value = np.asarray(packet.value, dtype=float)
                if value.shape == (_FIELDS[packet.name][1],) and np.isfinite(value).all():
                    row[_FIELDS[packet.name][0]] = value
        self.rows.append(row)

    def __len__(self) -> int:
        return len(self.rows)

    def recording(self, source: str, unwrapper: CounterUnwrapper) -> tuple[InertialRecording | None, int]:
        """``(recording, duplicates)``; the recording is None without a usable sample counter."""
        rows = [r for r in self.rows if "counter" in r]
        if not rows:
            return None, 0
        counter, keep = unwrapper.unwrap_dedup(np.array([r["counter"] for r in rows], dtype=np.int64))
        rows = [r for r, k in zip(rows, keep) if k]
        first = int(counter[0])
        n = int(counter[-1]) - first + 1
        signals = {name: np.full((n, width), np.nan) for name, width in _FIELDS.values()}
        for r, c in zip(rows, counter):
            for name, _ in _FIELDS.values():
                if name in r:
                    signals[name][c - first] = r[name]
        stf = np.array([r.get("stf", -1) for r in rows], dtype=np.int64)
        ok = (stf[1:] >= 0) & (stf[:-1] >= 0) & (np.diff(counter) > 0)
        rate, rate_source = 100.0, "assumed 100 Hz (no SampleTimeFine)"
        if ok.any():
            ticks = float(np.median(np.mod(np.diff(stf)[ok], 2**32) / np.diff(counter)[ok]))
            if ticks > 0:
                rate, rate_source = TICKS_PER_S / ticks, "SampleTimeFine"
        track = SensorTrack(name="MTi", counter=np.arange(first, first + n, dtype=np.int64), device_id=None,
                            **signals)
        provenance = Provenance(source=source, format="xbus log (MTData2)",
                                details={"rate_source": rate_source})
        return InertialRecording((track,), rate, provenance), int((~keep).sum())
