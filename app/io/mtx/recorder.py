"""Record a live session: raw log and MT Manager exports, both written as the samples arrive.

Under ``out`` (a folder named like the take) the recorder leaves
``<name>.xbus`` (the raw bytes, Configuration first, crash-safe; see
:mod:`app.io.mtx.rawlog`) and one MT Manager text export per sensor
(:class:`app.io.xsens.writer.MtManagerStream`, the blocks each
:meth:`Recorder.poll` drains appended by the recorder's own writer thread,
:class:`~app.io.mtx.block_writer.BlockWriter`, so the caller of ``poll`` -- the
GUI thread in the live preview -- never writes; dropped samples are NaN rows), named by body place
through a device mapping or else by device id.  Nothing of the take is held in
memory (unless ``keep_samples``), so a take may last for hours and stopping
it is instant.  If the port vanishes the session ends by itself;
:meth:`Recorder.stop` still writes everything received.  If an export cannot
be written (a full disk) the raw log goes on and the result says so:
``xmodal replay`` rebuilds the exports from it.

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

import numpy as np

from app.io.errors import MotionFileError
from app.io.xsens.writer import ExportSensor, MtManagerStream

from .block_writer import BlockWriter
from .rawlog import LOG_SUFFIX, RawLogWriter
from .reader import StreamMark
from .replay import sensor_names
from .samples import SampleBlock
from .session import DeviceInfo, MtxSession
from .take_folder import release, reserve_take_folder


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
        rate = f"{self.rate_hz:6.1f} Hz" if self.elapsed_s >= 1.0 else "  … Hz"  # no rate from < 1 s of data
        text = (f"{self.elapsed_s:7.1f} s  {self.samples:8d} samples  {rate}  "
                f"dropped {self.dropped}  checksum errors {self.checksum_errors}")
        return text + (f"  ({self.ended})" if self.ended else "")


@dataclass(frozen=True)
class RecordResult:
    """What a finished recording left on disk."""

    log: Path
    exports: tuple[Path, ...]
    status: RecorderStatus
    gaps: tuple[tuple[int, int], ...] = field(default=())
    export_error: str | None = None

    def lines(self) -> list[str]:
        out = [f"raw log: {self.log}"] + [f"export: {p}" for p in self.exports]
        if self.export_error:
            out.append(f"the exports stopped: {self.export_error}; `xmodal replay {self.log}` rebuilds them")
        out.append(f"{self.status.samples} samples, {self.status.dropped} dropped (by sample counter), "
                   f"{self.status.checksum_errors} corrupted frames")
        if self.status.ended:
            out.append(f"the session ended early: {self.status.ended}")
        return out


def free_take_folder(out: str | Path) -> Path:
    """``out`` if it does not exist or is an empty folder, else the first free ``out-2``, ``out-3``, ...

    A take is a folder named like its files, so recording into an existing take would replace its
    raw log and exports; the next free name keeps both takes.
    """
    out = Path(out)

    def free(path: Path) -> bool:
        return not path.exists() or (path.is_dir() and not any(path.iterdir()))

    if free(out):
        return out
    number = 2
    while not free(out.with_name(f"{out.name}-{number}")):
        number += 1
    return out.with_name(f"{out.name}-{number}")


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
    keep_samples : bool
        Also keep every sample in memory for :meth:`samples` (tests, benchmarks).
    """

    def __init__(self, port: str, out, *, rate: float = 100.0, mapping: dict[str, str] | None = None,
                 baudrate: int | None = None, keep_samples: bool = False, **session_options):
        self.port = port
        self.requested_out = Path(out)
        # reserved atomically: never into an existing take, nor into one another recorder is starting
        self.out = reserve_take_folder(self.requested_out)
        self.rate = rate
        self.mapping = mapping
        self.session_options = dict(session_options, baudrate=baudrate)
        self.session: MtxSession | None = None
        self.log: RawLogWriter | None = None
        self.info: DeviceInfo | None = None
        self.owns_session = True
        self.keep_samples = keep_samples
        self.exports: MtManagerStream | None = None
        self._writer: BlockWriter | None = None  # appends the drained blocks to the exports, off the caller's thread
        self.export_error: str | None = None
        self.first_sample: tuple[int, float] | None = None  # (counter, time.monotonic() received)
        self._next_counter: int | None = None  # the export row after the last one written
        self._blocks: list[SampleBlock] = []
        self._samples = 0
        self._started = 0.0
        self._rate_mark = (0.0, 0)
        self._rate_hz = 0.0
        self._first = StreamMark()  # totals of the stream when this recording began and ended
        self._last: StreamMark | None = None

    @classmethod
    def on_stream(cls, session: MtxSession, out, *, mapping: dict[str, str] | None = None,
                  keep_samples: bool = False) -> "Recorder":
        """A recorder joining ``session``, which measures already (``session.start(collect=False)``);
        :meth:`start` attaches to its stream, :meth:`stop` detaches and leaves it measuring."""
        recorder = cls(session.port_name, out, rate=session.configuration.sample_rate_hz, mapping=mapping,
                       keep_samples=keep_samples)
        recorder.session, recorder.info, recorder.owns_session = session, session.info, False
        return recorder

    @property
    def renamed(self) -> bool:
        """True when the requested take folder was taken and the recording went to the next free name."""
        return self.out != self.requested_out

    @property
    def log_path(self) -> Path:
        return self.out / f"{self.out.name}{LOG_SUFFIX}"

    def start(self) -> DeviceInfo:
        """Open the raw log and record from the next frame on; a recorder of its own first opens the
        port, configures the device and starts measuring.  On failure everything opened is closed
        and the take folder's reservation released."""
        try:
            return self._start()
        except BaseException:
            release(self.out)
            raise

    def _start(self) -> DeviceInfo:
        if not self.owns_session:
            self._open_exports()
            try:
                self.log = RawLogWriter(self.log_path, self.session.configuration_payload)
                self._first = self.session.attach(self.log.write, self.log.tick)
            except BaseException:
                self.exports.discard()
                if self.log is not None:
                    self.log.close()
                raise
            return self._begun()
        self.session = session = MtxSession(self.port, **self.session_options)
        try:
            session.read_device_info()
            session.configure(self.rate)
            self.info = session.info
            self._open_exports()
            self.log = RawLogWriter(self.log_path, session.configuration_payload)
            session.start(raw_sink=self.log.write, tick=self.log.tick)
        except BaseException:
            session.close()
            if self.exports is not None:
                self.exports.discard()
            if self.log is not None:
                self.log.close()
            raise
        return self._begun()

    def _open_exports(self) -> None:
        config = self.session.configuration
        ids = [d.device_id for d in config.devices]
        sensors = [ExportSensor(name, f"{did:08X}") for name, did in zip(sensor_names(ids, self.mapping), ids)]
        self.exports = MtManagerStream(self.out, stem=self.out.name, sensors=sensors, rate=config.sample_rate_hz)

    def _export(self, block: SampleBlock) -> None:
        """Append ``block`` to the exports on the counter grid: samples missing by the counter are NaN rows."""
        first = int(block.counter[0]) if self._next_counter is None else self._next_counter
        keep = block.counter >= first  # the counters are unwrapped and rising; never write a row twice
        counter = block.counter[keep]
        if self.export_error is not None or not len(counter):
            return
        n = int(counter[-1]) - first + 1
        grid = np.arange(first, first + n, dtype=np.int64)
        try:
            for k in range(block.n_devices):
                values = np.full((n, 13), np.nan)
                values[counter - first] = np.concatenate(
                    [block.acc[keep, k], block.gyr[keep, k], block.mag[keep, k], block.quat[keep, k]], axis=1)
                self.exports.write(k, grid, values)
            self.exports.flush()
        except MotionFileError as exc:  # the raw log still records everything
            self.export_error = str(exc)
        self._next_counter = first + n

    def _begun(self) -> DeviceInfo:
        self._writer = BlockWriter(self._export, name=f"xmodal-export-{self.out.name}")
        self._started = time.monotonic()
        self._rate_mark = (self._started, 0)
        return self.info

    def poll(self) -> RecorderStatus:
        """Take what arrived and return the status (call a few times a second)."""
        session = self.session
        block = session.buffer.drain()
        if block.n_samples:
            if self.first_sample is None:
                self.first_sample = (int(block.counter[0]), float(block.received[0]))
            self._writer.put(block)  # written by the writer thread: poll itself never touches the disk
            if self.keep_samples:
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

    def wait_exported(self) -> None:
        """Return once every block taken by :meth:`poll` so far is in the exports (or they stopped)."""
        if self._writer is not None:
            self._writer.wait()

    @property
    def ended(self) -> str | None:
        return None if self.session is None else self.session.ended

    def samples(self) -> SampleBlock:
        """Every sample taken by :meth:`poll` so far (one block); only with ``keep_samples``."""
        if not self.keep_samples:
            raise RuntimeError("this recorder streams its samples to disk; create it with keep_samples=True")
        return SampleBlock.concat(self._blocks, self.session.layout.n_devices)

    def stop(self) -> RecordResult:
        """Stop recording (and measuring, on a session of its own); close the log and the exports."""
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
            self._writer.close()  # the rows still queued reach the exports before they are closed
            if self._writer.error is not None and self.export_error is None:
                self.export_error = f"{self.out}: {self._writer.error}"
            if self._samples and self.export_error is None:
                try:
                    self.exports.close()
                except MotionFileError as exc:
                    self.export_error = str(exc)
            if not self._samples or self.export_error is not None:
                self.exports.discard()  # nothing received, or the exports broke off: the raw log counts
            release(self.out)  # the raw log now holds the folder
        exports = self.exports.paths if self._samples and self.export_error is None else ()
        gaps = session.buffer.stats.gaps[self._first.gaps:self._last.gaps if self._last else None]
        return RecordResult(self.log_path, exports, status, gaps, self.export_error)
