"""Replay a raw Xbus log: samples as an InertialRecording and a report of what the log lacks.

The log (:mod:`app.io.mtx.rawlog`, or any byte stream that holds a
Configuration before its MTData, such as MT Manager's ``.mtb``) is parsed in
chunks with the streaming parser and MTData is decoded in batches, so an hour
of five MTx replays in seconds.  Samples missing by the sample counter become
NaN rows in the recording and are listed; frames that failed their checksum
and bytes that were no frame are counted; an unfinished frame at the end
(a recorder killed mid-write) is reported, everything before it is kept.

Every intact frame is kept: the parser accepts a checksum-valid frame only
if its bus id, message id and length fit the log (MTData of the
Configuration's size, MTData2, Configuration, Error, all from the master),
and a false start that would swallow a following valid frame loses to it
(:class:`~app.io.xbus.parser.XbusParser` ``accept``).  A sample counter that
repeats or jumps back is a duplicated block (reported and dropped), not a
wrap.  A log of MTData2 (current MTi) needs no Configuration: its messages
describe themselves (:mod:`.replay_mtdata2`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording
from app.io.errors import MotionFileError
from app.io.xbus.configuration import Configuration, decode_configuration
from app.io.xbus.constants import BID_MASTER, MID
from app.io.xbus.errors import XbusProtocolError, decode_error
from app.io.xbus.frames import Message
from app.io.xbus.mtdata import decode_mtdata
from app.io.xbus.parser import XbusParser

from .rawlog import iter_log_chunks
from .replay_mtdata2 import Mtdata2Collector
from .samples import CounterUnwrapper, SampleBlock, block_from_batch, recording_from_block

BATCH = 20000


@dataclass
class ReplayReport:
    """What a log holds and lacks."""

    path: str
    configuration: Configuration | None = None
    samples: int = 0
    dropped: int = 0
    gaps: list[tuple[int, int]] = field(default_factory=list)
    checksum_errors: int = 0
    bytes_skipped: int = 0
    undecodable: int = 0
    unfinished_bytes: int = 0
    device_errors: list[str] = field(default_factory=list)
    other_configurations: int = 0
    duplicates: int = 0
    rejected_frames: int = 0
    mtdata2_rate: float | None = None

    def lines(self) -> list[str]:
        """The report for people, one fact per line."""
        c = self.configuration
        if c is None and self.mtdata2_rate:
            out = [f"{self.path}: {self.samples} samples of 1 MTi (MTData2) at {self.mtdata2_rate:g} Hz "
                   f"({self.samples / self.mtdata2_rate:.2f} s)"]
        else:
            rate = c.sample_rate_hz if c else float("nan")
            out = [f"{self.path}: {self.samples} samples of {len(c.devices) if c else 0} MTx at {rate:g} Hz "
                   f"({self.samples / rate if c else 0:.2f} s)"]
        gaps = ", ".join(f"after {a} ({n})" for a, n in self.gaps[:10]) + (" ..." if len(self.gaps) > 10 else "")
        out.append(f"  dropped samples (by sample counter): {self.dropped}"
                   + (f" in {len(self.gaps)} gaps: {gaps}" if self.gaps else ""))
        out.append(f"  corrupted frames (checksum errors): {self.checksum_errors}; "
                   f"bytes that were no frame: {self.bytes_skipped}")
        if self.duplicates:
            out.append(f"  duplicated samples (counter repeated or went back; dropped): {self.duplicates}")
        if self.rejected_frames:
            out.append(f"  false frame starts rejected (valid checksum, but no frame this log can hold): "
                       f"{self.rejected_frames}")
        if self.undecodable:
            out.append(f"  MTData not matching the configuration: {self.undecodable}")
        if self.other_configurations:
            out.append(f"  later Configuration messages with other settings (their data not used): "
                       f"{self.other_configurations}")
        for text in self.device_errors[:10]:
            out.append(f"  device error: {text}")
        if self.unfinished_bytes:
            out.append(f"  the log ends inside a frame ({self.unfinished_bytes} bytes): the recording was cut")
        return out


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """``recording`` is None when the log holds no sample."""

    recording: InertialRecording | None
    report: ReplayReport


class _Decoder:
    def __init__(self, report: ReplayReport):
        self.report = report
        self.layout = None
        self.payloads: list[bytes] = []
        self.blocks: list[SampleBlock] = []
        self.unwrapper = CounterUnwrapper(max_gaps=10_000)
        self.index = 0
        self.mtdata2 = Mtdata2Collector()

    def accept(self, bus_id: int, mid: int, length: int) -> bool:
        """Whether a checksum-valid frame is one this log can hold (see the module docstring)."""
        if bus_id != BID_MASTER:
            return False
        if mid == MID.MTDATA:
            return self.layout is None or length == self.layout.size
        return mid in (MID.MTDATA2, MID.CONFIGURATION, MID.ERROR)

    def configure(self, payload: bytes, origin: str) -> None:
        try:
            config = decode_configuration(Message(MID.CONFIGURATION, payload))
            layout = config.mtdata_layout()
        except (XbusProtocolError, ValueError) as exc:
            raise MotionFileError(origin, f"its Configuration message cannot be used ({exc})") from None
        if self.layout is None:
            self.report.configuration, self.layout = config, layout
        elif config != self.report.configuration:
            self.report.other_configurations += 1

    def add(self, payload: bytes) -> None:
        if self.layout is None or len(payload) != self.layout.size:
            self.report.undecodable += 1
            return
        self.payloads.append(payload)
        if len(self.payloads) >= BATCH:
            self.decode()

    def decode(self) -> None:
        if not self.payloads:
            return
        batch = decode_mtdata(self.payloads, self.layout)
        raw = batch.sample_counter
        self.payloads = []
        if raw is None:  # no counter sent: number the samples
            raw = (self.index + np.arange(batch.n_samples)) % (1 << 16)
            self.index += batch.n_samples
            self.blocks.append(block_from_batch(batch, self.unwrapper.unwrap(raw), 0.0))
            return
        counter, keep = self.unwrapper.unwrap_dedup(raw)
        block = block_from_batch(batch, np.zeros(batch.n_samples, np.int64), 0.0)
        self.blocks.append(SampleBlock(counter, block.acc[keep], block.gyr[keep], block.mag[keep],
                                       block.quat[keep], block.received[keep]))


def replay_log(path, mapping: dict[str, str] | None = None, chunk_size: int = 1 << 20) -> ReplayResult:
    """Parse the log at ``path``.

    Parameters
    ----------
    mapping : dict, optional
        Device id (``"00300A10"``) -> body place; unmapped sensors are named by device id.

    Raises
    ------
    MotionFileError
        The file cannot be read or holds no usable Configuration.
    """
    report = ReplayReport(str(path))
    decoder = _Decoder(report)
    parser = XbusParser(accept=decoder.accept)

    def handle(messages):
        for msg in messages:
            if msg.mid == MID.MTDATA:
                decoder.add(msg.payload)
            elif msg.mid == MID.MTDATA2:
                decoder.mtdata2.add(msg.payload)
            elif msg.mid == MID.CONFIGURATION:
                decoder.configure(msg.payload, str(path))
            elif msg.mid == MID.ERROR:
                try:
                    report.device_errors.append(str(decode_error(msg)))
                except XbusProtocolError as exc:
                    report.device_errors.append(str(exc))

    for chunk in iter_log_chunks(path, chunk_size):
        handle(parser.feed(chunk))
    pending = parser.pending
    last = parser.flush()  # frames held back only to judge a false start inside them are complete
    report.unfinished_bytes = max(pending - sum(len(m.to_bytes()) for m in last), 0)
    handle(last)
    decoder.decode()
    report.checksum_errors, report.bytes_skipped = parser.stats.checksum_errors, parser.stats.bytes_skipped
    report.rejected_frames = parser.stats.rejected
    if report.configuration is None:
        if len(decoder.mtdata2):
            return _mtdata2_result(path, decoder, report)
        raise MotionFileError(path, "is not an Xbus log: it holds no Configuration message (0x0D) to "
                                    "say what its data are, and no MTData2 (0x36)")
    report.duplicates = decoder.unwrapper.duplicates
    report.dropped, report.gaps = decoder.unwrapper.dropped, decoder.unwrapper.gaps
    block = SampleBlock.concat(decoder.blocks, len(report.configuration.devices))
    report.samples = block.n_samples
    if not block.n_samples:
        return ReplayResult(None, report)
    ids = [d.device_id for d in report.configuration.devices]
    names = sensor_names(ids, mapping)
    recording = recording_from_block(block, rate=report.configuration.sample_rate_hz, device_ids=ids,
                                     names=names, source=str(path), fmt="xbus log",
                                     details={"dropped_samples": report.dropped,
                                              "checksum_errors": report.checksum_errors})
    return ReplayResult(recording, report)


def _mtdata2_result(path, decoder: _Decoder, report: ReplayReport) -> ReplayResult:
    recording, report.duplicates = decoder.mtdata2.recording(str(path), decoder.unwrapper)
    report.undecodable += decoder.mtdata2.undecodable
    report.dropped, report.gaps = decoder.unwrapper.dropped, decoder.unwrapper.gaps
    if recording is None:
        raise MotionFileError(path, "its MTData2 messages carry no PacketCounter, so the samples cannot be "
                                    "put in order")
    report.samples = len(recording.sensors[0].counter) - report.dropped
    report.mtdata2_rate = recording.rate
    return ReplayResult(recording, report)


def sensor_names(device_ids, mapping: dict[str, str] | None) -> list[str]:
    """Body place from ``mapping`` (device id text -> name), else the device id."""
    mapping = {k.upper(): v for k, v in (mapping or {}).items()}
    return [mapping.get(f"{did:08X}", f"{did:08X}") for did in device_ids]


def log_path_of(folder_or_file) -> Path:
    """The ``.xbus`` log of a recording folder, or the file itself."""
    path = Path(folder_or_file)
    if path.is_dir():
        logs = sorted(path.glob("*.xbus"))
        if not logs:
            raise MotionFileError(path, "holds no .xbus raw log")
        return logs[0]
    return path
