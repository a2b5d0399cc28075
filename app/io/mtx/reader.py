"""The reader thread of a measuring session: port -> parser -> raw log -> buffer.

A plain :class:`threading.Thread` (no Qt event loop needed).  Every chunk read
goes through the streaming :class:`~app.io.xbus.parser.XbusParser`; the bytes
the parser has consumed then go to the raw sink (the crash-safe log) before
their MTData payloads are decoded, as one batch per chunk, into the
:class:`SampleBuffer`, so a sample any consumer sees is already on disk.  The
bytes of an unfinished frame are held back until the frame completes, so the
raw sink always starts and ends on a frame boundary.  Every other message
(acks, Error) goes to a queue the session waits on.

A raw sink can be attached to and detached from the running stream
(:meth:`StreamReader.attach`): the switch happens in the reader thread between
two chunks, together with the buffer's collecting for
:meth:`~SampleBuffer.drain`, so a recording started during a live preview
holds exactly the frames of its log and the samples after the switch.  When
the port disappears the thread keeps what it has, decodes the complete frames
still buffered and ends with a reason instead of raising.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import serial

from app.io.xbus.constants import MID
from app.io.xbus.errors import XbusProtocolError, decode_error
from app.io.xbus.frames import Message
from app.io.xbus.mtdata import decode_mtdata
from app.io.xbus.mtdata_layout import MtDataLayout
from app.io.xbus.parser import XbusParser

from .buffer import SampleBuffer


@dataclass(frozen=True)
class StreamMark:
    """Totals of a stream at the frame boundary where a raw sink was attached or detached.

    Attributes
    ----------
    samples, dropped, gaps : int
        The buffer's samples, samples dropped by the counter, and gaps listed, so far.
    checksum_errors : int
        The parser's corrupted frames so far.
    time : float
        ``time.monotonic()`` of the switch, s.
    """

    samples: int = 0
    dropped: int = 0
    gaps: int = 0
    checksum_errors: int = 0
    time: float = 0.0


@dataclass(eq=False)  # compared by identity: each request is one wait
class _Switch:
    sink: Callable[[bytes], None] | None
    tick: Callable[[], None] | None
    collect: bool
    mark: StreamMark | None = None
    done: threading.Event = field(default_factory=threading.Event)


@dataclass
class ReaderStats:
    """What the reader saw.

    Attributes
    ----------
    bytes_read : int
    mtdata : int
        MTData messages decoded.
    undecodable : int
        MTData messages whose length did not match the configuration.
    device_errors : list of str
        Error messages (0x42) the device sent while measuring.
    """

    bytes_read: int = 0
    mtdata: int = 0
    undecodable: int = 0
    device_errors: list[str] = field(default_factory=list)


class StreamReader(threading.Thread):
    """Reads ``port`` until :meth:`stop` or until the port goes away.

    Parameters
    ----------
    port : serial.Serial
        Open, with a short read timeout (it bounds how fast :meth:`stop` acts).
    layout : MtDataLayout
        Of the MTData the device sends.
    buffer : SampleBuffer
    parser : XbusParser
        Shared with the session, so its statistics cover the whole session.
    raw_sink : callable, optional
        ``raw_sink(bytes)`` for the bytes of complete frames (and skipped
        garbage) of every chunk, before they are decoded (the raw log).
    tick : callable, optional
        Called after each read (lets the raw log fsync on time when idle).
    """

    def __init__(self, port: serial.Serial, layout: MtDataLayout, buffer: SampleBuffer, parser: XbusParser,
                 raw_sink: Callable[[bytes], None] | None = None, tick: Callable[[], None] | None = None):
        super().__init__(name=f"xbus-reader {port.name}", daemon=True)
        self.port = port
        self.layout = layout
        self.buffer = buffer
        self.parser = parser
        self.raw_sink = raw_sink
        self.tick = tick
        self.stats = ReaderStats()
        self.control: queue.Queue[Message] = queue.Queue()
        self.ended: str | None = None  # why the thread stopped on its own (port vanished, log failed)
        self.failure: Exception | None = None  # the exception that stopped it, when one did
        self._stop_event = threading.Event()
        self._tail = b""  # the bytes the parser holds back (an unfinished frame), not yet given to the sink
        self._switch_lock = threading.Lock()
        self._switches: list[_Switch] = []
        self._closed = False  # the loop has ended: switches apply at once

    def stop(self, timeout: float = 2.0) -> None:
        """Ask the thread to finish and wait for it."""
        self._stop_event.set()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(timeout)

    def attach(self, sink: Callable[[bytes], None], tick: Callable[[], None] | None = None,
               timeout: float = 2.0) -> StreamMark:
        """Send the stream to ``sink`` from the next frame on and collect samples for
        :meth:`SampleBuffer.drain` from then on; returns the totals at that point."""
        return self._switch(_Switch(sink, tick, True), timeout)

    def detach(self, timeout: float = 2.0) -> StreamMark:
        """Stop the raw sink and the collecting after the last complete frame; returns the totals."""
        return self._switch(_Switch(None, None, False), timeout)

    def _switch(self, request: _Switch, timeout: float) -> StreamMark:
        with self._switch_lock:
            if self._closed:  # no loop to wait for: nothing arrives any more
                self._apply(request)
            else:
                self._switches.append(request)
        if not request.done.wait(timeout):
            with self._switch_lock:
                if request in self._switches:  # withdrawn: a sink given up on must never be written to
                    self._switches.remove(request)
                    raise TimeoutError(f"{self.port.name}: the reader thread did not answer within {timeout:g} s")
            request.done.wait()  # taken just now: it is being applied
        return request.mark

    def _apply(self, request: _Switch) -> None:
        self.raw_sink, self.tick = request.sink, request.tick
        self.buffer.set_collecting(request.collect)
        stats = self.buffer.stats
        request.mark = StreamMark(stats.samples, stats.dropped, len(stats.gaps), self.parser.stats.checksum_errors,
                                  time.monotonic())
        request.done.set()

    def _apply_switches(self) -> None:
        if self._switches:  # a plain read of a list: the lock is taken only when there is work
            with self._switch_lock:
                switches, self._switches = self._switches, []
            for request in switches:
                self._apply(request)

    def run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # never die silently: the session reports it
            self.ended = f"capture stopped: {type(exc).__name__}: {exc}"
            self.failure = exc
        finally:
            with self._switch_lock:
                self._closed = True
                switches, self._switches = self._switches, []
            for request in switches:
                self._apply(request)

    def _loop(self) -> None:
        port = self.port
        while not self._stop_event.is_set():
            self._apply_switches()
            try:
                data = port.read(port.in_waiting or 1)
            except (serial.SerialException, OSError, TypeError) as exc:
                # TypeError: pyserial's read on a port closed under it
                self.ended = f"the port went away while measuring ({exc})"
                if self.raw_sink is not None and self._tail:  # flush() may still find frames in it
                    self.raw_sink(self._tail)
                self._tail = b""
                self._handle(self.parser.flush())
                return
            if data:
                self.stats.bytes_read += len(data)
                messages = self.parser.feed(data)
                self._log(data)
                self._handle(messages)
            if self.tick is not None:
                self.tick()

    def _log(self, data: bytes) -> None:
        """Give the sink what the parser consumed; the parser's pending bytes are the end of the stream."""
        stream = self._tail + data
        cut = max(0, len(stream) - self.parser.pending)
        if self.raw_sink is not None and cut:
            self.raw_sink(stream[:cut])
        self._tail = stream[cut:]

    def _handle(self, messages: list[Message]) -> None:
        payloads = []
        for msg in messages:
            if msg.mid == MID.MTDATA:
                if len(msg.payload) == self.layout.size:
                    payloads.append(msg.payload)
                else:
                    self.stats.undecodable += 1
                continue
            if msg.mid == MID.ERROR:
                try:
                    self.stats.device_errors.append(str(decode_error(msg)))
                except XbusProtocolError as exc:
                    self.stats.device_errors.append(str(exc))
            self.control.put(msg)
        if payloads:
            self.buffer.append_batch(decode_mtdata(payloads, self.layout))  # stamped when available
            self.stats.mtdata += len(payloads)

    def wait_for(self, mid: int, timeout: float) -> Message | None:
        """The next control message answering request ``mid`` (its ack or an
        Error) within ``timeout`` s; others are dropped."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            try:
                msg = self.control.get(timeout=left)
            except queue.Empty:
                return None
            if msg.mid in ((mid + 1) & 0xFF, MID.ERROR):
                return msg
