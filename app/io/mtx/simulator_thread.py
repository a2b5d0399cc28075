"""The device loop of the simulator, shared by its two transports.

A :class:`~app.io.mtx.simulator.VirtualDevice` answers requests and produces
samples on its own clock; this thread moves its bytes.  The transports differ
only in how bytes reach the host: :class:`~app.io.mtx.pty_server.PtySimulator`
writes them into a pseudo-terminal (POSIX, for external programs), and
:class:`~app.io.mtx.protocol_xmodalsim.LoopbackSimulator` hands them to a
pyserial port object in the same process (every OS, the capture panel's demo
device).  One thread does everything (wait for host bytes with the next sample
deadline as timeout), so the device needs no locks; bytes for the host are
queued up to ``max_backlog`` bytes, then dropped, as a UART overruns.  When the
host's baud rate differs from the device's, the host's bytes are ignored and
the device's arrive as noise.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np

from app.io.xbus.parser import XbusParser

from .faults import NO_FAULTS, FaultPlan
from .simulator import VirtualDevice


class SimulatorThread:
    """A virtual device served by a background thread; subclasses provide the transport.

    Parameters
    ----------
    device : VirtualDevice
    faults : FaultPlan
    power_on : bool
        Boot at start (WakeUp, then Measurement after 500 ms unless the host
        answers); False starts in Config state.
    on_sample : callable, optional
        ``on_sample(counter, monotonic_time)`` after each MTData is written
        (the soak benchmark measures latency with it).
    max_backlog : int
        Bytes queued for the host beyond which new bytes are dropped.
    """

    #: the host-side name of the device (a pty path or a URL), set by the subclass
    port: str

    def __init__(self, device: VirtualDevice, faults: FaultPlan = NO_FAULTS, *, power_on: bool = True,
                 on_sample: Callable[[int, float], None] | None = None, max_backlog: int = 1 << 20):
        self.device = device
        self.faults = faults
        self.on_sample = on_sample
        self.max_backlog = max_backlog
        self.samples_made = 0
        self.samples_written = 0
        self.bytes_dropped = 0
        self.error: BaseException | None = None
        self._power_on = power_on
        self._outbox = bytearray()  # device -> host bytes not yet taken by the transport or the host
        self._lock = threading.Condition()
        self._stop = threading.Event()
        self._noise = np.random.default_rng(0)
        self._thread = threading.Thread(target=self._run, name=f"mtx-simulator {self.port}", daemon=True)

    # -- transport hooks ------------------------------------------------------------------------------
    def _host_baud_matches(self) -> bool:
        raise NotImplementedError

    def _flush(self) -> None:
        """Move queued bytes towards the host (as far as it takes them now)."""
        raise NotImplementedError

    def _wait_for_host(self, timeout: float) -> bytes:
        """Bytes the host sent within ``timeout`` s (b"" if none)."""
        raise NotImplementedError

    def _wait_until_host_read(self, timeout: float) -> None:
        """Return once the host has read everything queued (or after ``timeout`` s)."""
        raise NotImplementedError

    def _close(self) -> None:
        """Make the port vanish for the host."""
        raise NotImplementedError

    # -- life cycle -----------------------------------------------------------------------------------
    def start(self):
        """Start the thread (once; a second call, e.g. ``with serve(...)``, does nothing)."""
        if self._thread.ident is None:
            self._thread.start()
        return self

    def stop(self) -> None:
        """End the thread and close the transport (the port vanishes for the host)."""
        self._stop.set()
        with self._lock:
            self._lock.notify_all()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(2.0)
        self._close()

    disconnect = stop

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    # -- the device loop ------------------------------------------------------------------------------
    def _send(self, data: bytes, matches: bool) -> None:
        if not data:
            return
        if not matches:  # the host hears the device at the wrong speed: noise
            data = self._noise.integers(0, 256, len(data), dtype=np.uint8).tobytes()
        with self._lock:
            if len(self._outbox) + len(data) > self.max_backlog:
                self.bytes_dropped += len(data)
                return
            self._outbox += data

    def _run(self) -> None:
        try:
            self._loop()
        except OSError as exc:  # the transport went away under us
            self.error = exc
        finally:
            self._close()

    def _loop(self) -> None:
        device, faults, parser = self.device, self.faults, XbusParser()
        if self._power_on:
            self._send(b"".join(device.power_on(time.monotonic())), True)
        while not self._stop.is_set():
            now = time.monotonic()
            for frame in device.poll(now):  # may switch the device's baud rate: compare afterwards
                self._send(frame, self._host_baud_matches())
            matches = self._host_baud_matches()
            due = list(device.due_samples(now))
            if faults.disconnect_after is not None:
                # a late loop (a loaded machine) finds several samples due at once: never make more than the
                # fault plan's count, or the port would vanish after 41 samples instead of 40
                due = due[:max(0, faults.disconnect_after - self.samples_made)]
            for counter, frame in due:
                number = self.samples_made
                self.samples_made += 1
                wire = faults.sample_frame(number, frame)
                self._send(wire + faults.stream_error_after(number), matches)
                if wire:
                    self.samples_written += 1
            self._flush()
            if due and self.on_sample is not None:
                written_at = time.monotonic()
                for counter, _ in due:
                    self.on_sample(counter, written_at)
            if faults.disconnect_after is not None and self.samples_made >= faults.disconnect_after:
                self._wait_until_host_read(0.5)  # what was written counts as received
                return
            data = self._wait_for_host(min(0.05, max(0.0, device.next_deadline - time.monotonic())))
            if not data or not self._host_baud_matches():
                continue  # nothing, or framing errors on the device side: nothing it understands
            for msg in parser.feed(data):
                for frame in faults.reply_override(msg) or device.handle(msg, time.monotonic()):
                    self._send(frame, True)
            self._flush()
