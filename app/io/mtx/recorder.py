"""Record a live session: raw log while measuring, MT Manager exports when it stops.

Under ``out`` (a folder named like the take) the recorder leaves
``<name>.xbus`` (the raw bytes, Configuration first, crash-safe; see
:mod:`app.io.mtx.rawlog`) and, on stop, one MT Manager text export per sensor
written by :func:`app.io.xsens_writer.write_mtmanager`, named by body place
through a device mapping or else by device id.  If the port vanishes the
session ends by itself; :meth:`Recorder.stop` still writes everything received.

A recorder either opens its own session (:meth:`Recorder.start`, the
``xmodal record`` path: measuring and logging begin together) or joins a
session that is already measuring for a live preview
(:meth:`Recorder.on_stream`): it attaches its log to the running stream at a
frame boundary and detaches on stop, leaving the session measuring.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from app.io.xsens_writer import write_mtmanager

from .rawlog import LOG_SUFFIX, RawLogWriter
from .reader import StreamMark
from .replay import sensor_names
from .samples import SampleBlock, recording_from_block
from .session import DeviceInfo, MtxSession


@dataclass(frozen=True)
class RecorderStatus:
    """One status-line's worth of numbers."""

    elapsed_s: float
    samples: int
    rate_hz: float
    dropped: int
    checksum_errors: int
    ended: str | None

    def line(self) -> str:
        text = (f"{self.elapsed_s:7.1f} s  {self.samples:8d} samples  {self.rate_hz:6.1f} Hz  "
                f"dropped {self.dropped}  checksum errors {self.checksum_errors}")
        return text + (f"  ({self.ended})" if self.ended else "")


@dataclass(frozen=True)
class RecordResult:
    """What a finished recording left on disk."""

    log: Path
    exports: tuple[Path, ...]
    status: RecorderStatus
    gaps: tuple[tuple[int, int], ...] = field(default=())

    def lines(self) -> list[str]:
        out = [f"raw log: {self.log}"] + [f"export: {p}" for p in self.exports]
        out.append(f"{self.status.samples} samples, {self.status.dropped} dropped (by sample counter), "
                   f"{self.status.checksum_errors} corrupted frames")
        if self.status.ended:
            out.append(f"the session ended early: {self.status.ended}")
        return out


class Recorder:
    """A recording from the device on ``port`` into the folder ``out``.

    Parameters
    ----------
    port : str
    out : str or Path
        Folder for the take; its name is the stem of every file.
    rate : float
        Hz.
    mapping : dict, optional
        Device id text -> body place.
    baudrate : int, optional
        Skip the baud-rate search.
    """

    def __init__(self, port: str, out, *, rate: float = 100.0, mapping: dict[str, str] | None = None,
                 baudrate: int | None = None, **session_options):
        self.port = port
        self.out = Path(out)
        self.rate = rate
        self.mapping = mapping
        self.session_options = dict(session_options, baudrate=baudrate)
        self.session: MtxSession | None = None
        self.log: RawLogWriter | None = None
        self.info: DeviceInfo | None = None
        self.owns_session = True
        self._blocks: list[SampleBlock] = []
        self._samples = 0
        self._started = 0.0
        self._rate_mark = (0.0, 0)
        self._rate_hz = 0.0
        self._first = StreamMark()  # totals of the stream when this recording began and ended
        self._last: StreamMark | None = None

    @classmethod
    def on_stream(cls, session: MtxSession, out, *, mapping: dict[str, str] | None = None) -> "Recorder":
        """A recorder joining ``session``, which measures already (``session.start(collect=False)``);
        :meth:`start` attaches to its stream, :meth:`stop` detaches and leaves it measuring."""
        recorder = cls(session.port_name, out, rate=session.configuration.sample_rate_hz, mapping=mapping)
        recorder.session, recorder.info, recorder.owns_session = session, session.info, False
        return recorder

    @property
    def log_path(self) -> Path:
        return self.out / f"{self.out.name}{LOG_SUFFIX}"

    def start(self) -> DeviceInfo:
        """Open the raw log and record from the next frame on; a recorder of its own first opens the
        port, configures the device and starts measuring.  On failure everything opened is closed."""
        if not self.owns_session:
            self.log = RawLogWriter(self.log_path, self.session.configuration_payload)
            try:
                self._first = self.session.attach(self.log.write, self.log.tick)
            except BaseException:
                self.log.close()
                raise
            return self._begun()
        self.session = session = MtxSession(self.port, **self.session_options)
        try:
            session.read_device_info()
            session.configure(self.rate)
            self.info = session.info
            self.log = RawLogWriter(self.log_path, session.configuration_payload)
            session.start(raw_sink=self.log.write, tick=self.log.tick)
        except BaseException:
            session.close()
            if self.log is not None:
                self.log.close()
            raise
        return self._begun()

    def _begun(self) -> DeviceInfo:
        self._started = time.monotonic()
        self._rate_mark = (self._started, 0)
        return self.info

    def poll(self) -> RecorderStatus:
        """Take what arrived and return the status (call a few times a second)."""
        session = self.session
        block = session.buffer.drain()
        if block.n_samples:
            self._blocks.append(block)
            self._samples += block.n_samples
        now = time.monotonic()
        mark_t, mark_n = self._rate_mark
        if now - mark_t >= 1.0:
            self._rate_hz = (self._samples - mark_n) / (now - mark_t)
            self._rate_mark = (now, self._samples)
        last = self._last  # once stopped, the totals at the end (a preview may go on)
        dropped = last.dropped if last else session.buffer.stats.dropped
        checksum_errors = last.checksum_errors if last else session.reader.parser.stats.checksum_errors
        return RecorderStatus(now - self._started, self._samples, self._rate_hz, dropped - self._first.dropped,
                              checksum_errors - self._first.checksum_errors, session.ended)

    @property
    def ended(self) -> str | None:
        return None if self.session is None else self.session.ended

    def samples(self) -> SampleBlock:
        """Every sample taken by :meth:`poll` so far (one block)."""
        return SampleBlock.concat(self._blocks, self.session.layout.n_devices)

    def stop(self) -> RecordResult:
        """Stop recording (and measuring, on a session of its own), close the log, write one export per sensor."""
        session = self.session
        try:
            if self.owns_session:
                session.stop()
            else:
                self._last = session.detach()
            status = self.poll()
        finally:
            if self.owns_session:
                session.close()
            self.log.close()
        exports: tuple[Path, ...] = ()
        block = self.samples()
        if block.n_samples:
            ids = [d.device_id for d in session.configuration.devices]
            recording = recording_from_block(block, rate=session.configuration.sample_rate_hz, device_ids=ids,
                                             names=sensor_names(ids, self.mapping), source=str(self.log_path),
                                             fmt="xbus live")
            exports = tuple(write_mtmanager(recording, self.out, stem=self.out.name))
        gaps = session.buffer.stats.gaps[self._first.gaps:self._last.gaps if self._last else None]
        return RecordResult(self.log_path, exports, status, gaps)
