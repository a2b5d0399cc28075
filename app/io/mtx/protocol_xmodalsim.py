"""The simulator as a pyserial URL, ``xmodalsim://NAME``, in the same process, on every OS.

pyserial opens URLs through the modules of ``serial.protocol_handler_packages``
(``protocol_<scheme>.Serial``); :mod:`app.io.mtx.port` registers this package,
so ``serial.serial_for_url("xmodalsim://demo")`` returns a :class:`Serial`
whose bytes go to and come from a :class:`LoopbackSimulator` thread.  The
session code (:class:`~app.io.mtx.session.MtxSession`, the reader, the
recorder) cannot tell it from a USB adapter, so the capture panel's demo
device runs the real host path on Windows, macOS and Linux alike.  (The scheme
has no hyphen because pyserial turns it into a module name.)

``xmodalsim://NAME`` opens the simulator :func:`serve` registered under NAME;
an unregistered NAME starts a device on the demo performer for as long as the
port is open, with the URL's query choosing it:
``xmodalsim://demo?sensors=1&rate=100&baud=115200`` (so ``xmodal record --port
xmodalsim://demo`` works without hardware on any system); ``motion=walk,squat``
has the performer do those motion classes in turn instead of the whole demo take.  Written here because
pyserial's own ``loop://`` only echoes.
"""

from __future__ import annotations

import itertools
import threading
import time
import urllib.parse

from serial import SerialBase, SerialException
from serial.serialutil import PortNotOpenError, to_bytes

from .simulator_thread import SimulatorThread

SCHEME = "xmodalsim"
_REGISTRY: dict[str, "LoopbackSimulator"] = {}
_REGISTRY_LOCK = threading.Lock()
_NAMES = itertools.count(1)


class LoopbackSimulator(SimulatorThread):
    """A virtual device whose host end is a :class:`Serial` in this process.

    Parameters are those of :class:`~app.io.mtx.simulator_thread.SimulatorThread`
    and ``name``, the NAME of its URL.
    """

    def __init__(self, device, faults=None, *, name: str, **options):
        self.port = f"{SCHEME}://{name}"
        args = (device,) if faults is None else (device, faults)
        super().__init__(*args, **options)
        self._inbox = bytearray()  # host -> device
        self._closed = False
        self.host_baudrate = device.baudrate

    # -- the device side (the simulator thread) -------------------------------------------------------
    def _host_baud_matches(self) -> bool:
        return self.host_baudrate == self.device.baudrate

    def _flush(self) -> None:
        with self._lock:
            self._lock.notify_all()

    def _wait_for_host(self, timeout: float) -> bytes:
        with self._lock:
            self._lock.wait_for(lambda: self._inbox or self._stop.is_set(), timeout)
            data, self._inbox = bytes(self._inbox), bytearray()
        return data

    def _wait_until_host_read(self, timeout: float) -> None:
        with self._lock:
            self._lock.wait_for(lambda: not self._outbox, timeout)

    def _close(self) -> None:
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        with _REGISTRY_LOCK:
            if _REGISTRY.get(self.port.split("://", 1)[1]) is self:
                del _REGISTRY[self.port.split("://", 1)[1]]

    # -- the host side (the Serial object, any thread) ------------------------------------------------
    def _gone(self) -> SerialException:
        return SerialException(f"{self.port}: the device went away (the simulator stopped)")

    def host_write(self, data: bytes) -> None:
        with self._lock:
            if self._closed:
                raise self._gone()
            self._inbox += data
            self._lock.notify_all()

    def host_read(self, size: int, timeout: float | None) -> bytes:
        with self._lock:
            if not self._outbox and not self._closed and timeout != 0:
                self._lock.wait_for(lambda: self._outbox or self._closed, timeout)
            if not self._outbox and self._closed:
                raise self._gone()
            data = bytes(self._outbox[:size])
            del self._outbox[:size]
            self._lock.notify_all()
        return data

    def host_pending(self) -> int:
        with self._lock:
            if self._closed and not self._outbox:
                raise self._gone()
            return len(self._outbox)

    def host_discard_input(self) -> None:
        with self._lock:
            self._outbox.clear()
            self._lock.notify_all()


def serve(device, faults=None, *, name: str | None = None, **options) -> LoopbackSimulator:
    """Start ``device`` on a new ``xmodalsim://`` URL (``.port``); :meth:`~SimulatorThread.stop` ends it."""
    name = name or f"device-{next(_NAMES)}"
    with _REGISTRY_LOCK:
        if name in _REGISTRY:
            raise ValueError(f"{SCHEME}://{name} is already serving a device")
        sim = LoopbackSimulator(device, faults, name=name, **options)
        _REGISTRY[name] = sim
    return sim.start()


def _demo_for(name: str, query: dict[str, list[str]]) -> LoopbackSimulator:
    """An unregistered NAME: a device on the demo performer, chosen by the URL's query."""
    from .signals import class_signals, load_signals
    from .simulator import VirtualDevice
    from .url_limits import check_url_values

    def number(key, default, kind):
        try:
            return kind(query.get(key, [default])[0])
        except ValueError:
            raise SerialException(f"{SCHEME}://{name}: {key} must be a number, not {query[key][0]!r}") from None

    unknown = set(query) - {"sensors", "rate", "baud", "motion"}
    if unknown:
        raise SerialException(f"{SCHEME}://{name}: unknown option {sorted(unknown)[0]!r} "
                              "(known: sensors, rate, baud, motion)")
    sensors, rate, baud = number("sensors", 5, int), number("rate", 100.0, float), number("baud", 115200, int)
    motion = query.get("motion", [""])[0]
    check_url_values(f"{SCHEME}://{name}", sensors=sensors, rate=rate, baud=baud, motion=motion)
    try:  # motion=walk,squat: the performer does these classes in turn (looped), else the whole demo take
        signals = class_signals(motion.split(","), rate, sensors) if motion else load_signals(None, rate, sensors)
    except ValueError as exc:
        raise SerialException(f"{SCHEME}://{name}: {exc}") from None
    device = VirtualDevice(signals, xbus_master=sensors > 1, baudrate=baud)
    return LoopbackSimulator(device, name=f"{name}-{next(_NAMES)}").start()


class Serial(SerialBase):
    """pyserial's port API over a :class:`LoopbackSimulator` (what ``serial_for_url`` returns)."""

    def open(self) -> None:
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        if self.is_open:
            raise SerialException("Port is already open.")
        parts = urllib.parse.urlsplit(self._port)
        if parts.scheme != SCHEME or not parts.netloc:
            raise SerialException(f"expected {SCHEME}://NAME[?sensors=N&rate=HZ&baud=BD&motion=CLASS,...], "
                                  f"not {self._port!r}")
        with _REGISTRY_LOCK:
            sim = _REGISTRY.get(parts.netloc)
        self._owned = sim is None
        self._sim = sim if sim is not None else _demo_for(parts.netloc, urllib.parse.parse_qs(parts.query))
        self.is_open = True
        self._reconfigure_port()

    def close(self) -> None:
        if self.is_open and self._owned:
            self._sim.stop()
        self.is_open = False

    def _reconfigure_port(self, force_update: bool = False) -> None:
        if self.is_open:
            self._sim.host_baudrate = self._baudrate  # a wrong rate turns the device's bytes into noise

    def _check(self) -> LoopbackSimulator:
        if not self.is_open:
            raise PortNotOpenError()
        return self._sim

    @property
    def in_waiting(self) -> int:
        return self._check().host_pending()

    def read(self, size: int = 1) -> bytes:
        sim, data = self._check(), bytearray()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        while len(data) < size:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            data += sim.host_read(size - len(data), left)
            if left == 0.0:
                break
        return bytes(data)

    def write(self, data) -> int:
        data = to_bytes(data)
        self._check().host_write(data)
        return len(data)

    def flush(self) -> None:
        self._check()

    def reset_input_buffer(self) -> None:
        self._check().host_discard_input()

    def reset_output_buffer(self) -> None:
        self._check()  # writes reach the device at once: nothing is waiting

    @property
    def out_waiting(self) -> int:
        return 0

    # modem lines: the Xbus Master wants RTS/DTR asserted; the simulator does not model them
    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass

    cts = dsr = property(lambda self: True)
    ri = cd = property(lambda self: False)
