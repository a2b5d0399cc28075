"""Serve a :class:`~app.io.mtx.simulator.VirtualDevice` on a pseudo-terminal (POSIX only).

``os.openpty()`` gives a master and a slave; the host opens the slave's path
(``/dev/pts/N``) with pyserial exactly like a USB serial adapter, so another
program (``xmodal record``, MT Manager under Wine, a user's script) can talk to
the simulator.  Inside xmodal the in-process transport
:mod:`app.io.mtx.protocol_xmodalsim` is used instead, which works on every OS.
A pty does not enforce the baud rate, so the server reads the speed the host
set (the termios of master and slave are shared).  The master fd is
non-blocking; the loop itself is :class:`~app.io.mtx.simulator_thread.SimulatorThread`.

``pty``, ``termios``, ``fcntl`` and ``tty`` exist on Linux and macOS only; they
are imported when a :class:`PtySimulator` is made, so this module imports on
Windows too (and :func:`pty_supported` says whether it can work).
"""

from __future__ import annotations

import os
import select
import struct
import time

from .faults import NO_FAULTS, FaultPlan
from .simulator import VirtualDevice
from .simulator_thread import SimulatorThread

_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)


def pty_supported() -> bool:
    """True where pseudo-terminals exist (POSIX: Linux, macOS)."""
    return os.name == "posix" and hasattr(os, "openpty")


class PtySimulator(SimulatorThread):
    """A virtual device on a pty, running in a background thread.

    Parameters are those of :class:`~app.io.mtx.simulator_thread.SimulatorThread`.

    Examples
    --------
    >>> with PtySimulator(device) as sim:          # doctest: +SKIP
    ...     session = MtxSession(sim.port)
    """

    def __init__(self, device: VirtualDevice, faults: FaultPlan = NO_FAULTS, **options):
        if not pty_supported():
            raise OSError("pseudo-terminals exist on Linux and macOS only")
        import fcntl
        import termios
        import tty

        self._fcntl, self._termios = fcntl, termios
        self._speeds = {getattr(termios, f"B{b}"): b for b in _BAUDS if hasattr(termios, f"B{b}")}
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        super().__init__(device, faults, **options)

    def _close(self) -> None:
        for name in ("_master", "_slave"):
            fd = getattr(self, name)
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
                setattr(self, name, -1)

    def _wait_until_host_read(self, timeout: float) -> None:
        """Wait until the host has read everything written (the kernel moves bytes from
        master to slave asynchronously, so an empty queue must stay empty for a moment)."""
        deadline = time.monotonic() + timeout
        quiet = 0
        while time.monotonic() < deadline and quiet < 3:
            self._flush()
            raw = self._fcntl.ioctl(self._slave, self._termios.FIONREAD, b"\0\0\0\0")
            waiting = struct.unpack("i", raw)[0]
            quiet = quiet + 1 if not waiting and not self._outbox else 0
            time.sleep(0.01)

    def _host_baud_matches(self) -> bool:
        try:
            speed = self._termios.tcgetattr(self._master)[5]
        except self._termios.error:
            return True
        return self._speeds.get(speed, self.device.baudrate) == self.device.baudrate

    def _flush(self) -> None:
        with self._lock:
            while self._outbox:
                try:
                    written = os.write(self._master, self._outbox)
                except BlockingIOError:
                    return
                del self._outbox[:written]

    def _wait_for_host(self, timeout: float) -> bytes:
        readable, _, _ = select.select([self._master], [self._master] if self._outbox else [], [], timeout)
        if not readable:
            return b""
        try:
            return os.read(self._master, 65536)
        except BlockingIOError:
            return b""
