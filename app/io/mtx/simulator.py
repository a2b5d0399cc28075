"""Virtual MTx and virtual Xbus Master with N MTx: the device side of the protocol, without I/O.

:class:`VirtualDevice` answers every message of a session as the spec says
(sections 4, 5, 13): Config and Measurement states, WakeUp / WakeUpAck after
power-up and Reset (500 ms to answer, else Measurement with the stored
settings, Configuration sent first), requests with an empty Set-MID, Error
0x04 for unknown or wrong-state messages, 0x03 for a bad period, 0x20 for a
bad baud rate, 0x21 for impossible output combinations, InitBus and per-MT
addressing (BID k) on the Master.  It paces MTData against absolute deadlines
``t0 + k·T`` (no drift).  Transport is left to :mod:`app.io.mtx.pty_server`,
and in-process tests can call :meth:`handle` / :meth:`due_samples` directly.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from app.io.xbus import messages as xm
from app.io.xbus.configuration import Configuration, DeviceConfiguration, encode_configuration
from app.io.xbus.constants import BAUD_CODES, BAUD_TO_CODE, BID_MASTER, MAX_PAYLOAD, MID, rate_for_period
from app.io.xbus.frames import Message, build_frame
from app.io.xbus.mtdata_layout import device_fields, mtdata_layout

from .port import frame_bits
from .sample_encoder import SampleEncoder
from .simulator_config import FACTORY_MODE, FACTORY_PERIOD, FACTORY_SETTINGS, config_reply, error_frame
from .signals import SensorSignals

XM_DEVICE_ID = 0x00100B40
FIRST_MTX_ID = 0x00300A10
WAKEUP_WINDOW_S = 0.5
FACTORY = {"mode": FACTORY_MODE, "settings": FACTORY_SETTINGS, "period": FACTORY_PERIOD}  # spec section 4


@dataclass
class VirtualTracker:
    """The stored settings of one simulated MTx."""

    device_id: int
    product_code: str
    firmware: tuple[int, int, int] = (2, 5, 1)
    output_mode: int = FACTORY["mode"]
    output_settings: int = FACTORY["settings"]


class VirtualDevice:
    """A standalone MTx (one unit) or an Xbus Master with ``signals.n_sensors`` MTx.

    Parameters
    ----------
    signals : SensorSignals
        What the units measure (looped).
    xbus_master : bool, optional
        Default: True for more than one unit.
    baudrate : int
        Stored baud rate (the host must find it).
    counter_start : int
        First sample counter.
    enforce_bandwidth : bool
        Refuse GoToMeasurement with Error 0x18 when the output needs more
        bits per second than the baud rate carries (spec section 13).
    reset_delay : float
        Seconds from ResetAck to WakeUp (reboot time).
    """

    def __init__(self, signals: SensorSignals, *, xbus_master: bool | None = None, baudrate: int = 115200,
                 counter_start: int = 0, enforce_bandwidth: bool = True, reset_delay: float = 0.1):
        self.signals = signals
        self.xbus_master = signals.n_sensors > 1 if xbus_master is None else bool(xbus_master)
        if signals.n_sensors > 1 and not self.xbus_master:
            raise ValueError("several MTx on one port need an Xbus Master")
        code = "MTx-49A53G25" if self.xbus_master else "MTx-28A53G25"  # Xbus vs RS-232 variant
        self.trackers = [VirtualTracker(FIRST_MTX_ID + k, code) for k in range(signals.n_sensors)]
        self.master_id = XM_DEVICE_ID if self.xbus_master else self.trackers[0].device_id
        self.master_product_code = "XM-B-XB3" if self.xbus_master else code  # XM code format: [inferred]
        self.master_firmware = (1, 3, 0) if self.xbus_master else self.trackers[0].firmware
        self.baudrate = baudrate
        self.period = FACTORY["period"]
        self.skip = 0
        self.bus_power = True
        self.enforce_bandwidth = enforce_bandwidth
        self.reset_delay = reset_delay
        self.state = "config"
        self.counter = counter_start % (1 << 16)
        self.signal_position = 0
        self._next_signals: SensorSignals | None = None  # set by perform() (any thread), taken by the device loop
        self._switch_lock = threading.Lock()
        self.switched_at: int | None = None  # sample counter of the first sample of the last perform()
        self._pending_baud: int | None = None
        self._event_at = 0.0
        self._encoder: SampleEncoder | None = None
        self._t0 = self._k = 0

    # -- what the host can ask about ----------------------------------------

    def layout(self):
        return mtdata_layout([t.output_mode for t in self.trackers], [t.output_settings for t in self.trackers],
                             len(self.trackers), xbus_master=self.xbus_master)

    def configuration(self) -> Configuration:
        layout = self.layout()
        devices = tuple(DeviceConfiguration(t.device_id, block.size, t.output_mode, t.output_settings)
                        for t, block in zip(self.trackers, layout.devices))
        return Configuration(self.master_id, self.period, 0 if self.xbus_master else self.skip, 0, 0, 0,
                             "20100301", "12000000", devices)

    @property
    def rate_hz(self) -> float:
        return rate_for_period(self.period * (1 + (0 if self.xbus_master else self.skip)))

    def mapping(self) -> dict[str, str]:
        """Device id (``00300A10``) -> body place, in bus order."""
        return {f"{t.device_id:08X}": name for t, name in zip(self.trackers, self.signals.names)}

    def mapping_toml(self) -> str:
        """The mapping as a ``resources/devices``-style TOML file."""
        lines = ["# Simulated Xsens MTx units (xmodal simulate-mtx): device id -> body place", "",
                 "[device]", f'name = "xmodal simulator, {self.signals.source}"', f"rate_hz = {self.rate_hz!r}"]
        for did, name in self.mapping().items():
            lines += ["", "[[sensors]]", f'device_id = "{did}"', f'name = "{name}"']
        return "\n".join(lines) + "\n"

    # -- timed behaviour --------------------------------------------------------

    def power_on(self, now: float) -> list[bytes]:
        """Boot: WakeUp now, Measurement after 500 ms without WakeUpAck."""
        if self._pending_baud is not None:
            self.baudrate, self._pending_baud = self._pending_baud, None
        self.state, self._event_at = "awaiting_wakeup_ack", now + WAKEUP_WINDOW_S
        return [xm.wake_up()]

    def poll(self, now: float) -> list[bytes]:
        """Frames due by timers (reboot, the WakeUp window)."""
        if self.state == "booting" and now >= self._event_at:
            return self.power_on(now)
        if self.state == "awaiting_wakeup_ack" and now >= self._event_at:
            self._start_measurement(now)
            return [build_frame(MID.CONFIGURATION, encode_configuration(self.configuration()))]
        return []

    @property
    def measuring(self) -> bool:
        return self.state == "measurement" and self.skip != 0xFFFF

    @property
    def next_deadline(self) -> float:
        """``time.monotonic()`` at which the next MTData is due (inf when not streaming)."""
        return self._t0 + (self._k + 1) * self.period_s if self.measuring else float("inf")

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    def perform(self, signals: SensorSignals) -> None:
        """Measure ``signals`` from the next sample on (thread-safe: the device loop takes them over).

        The demo device switches what the performer does this way (e.g. to
        another motion class); ``switched_at`` then holds the sample counter of
        the first sample of the new signals.  They must have the same units.
        """
        if signals.names != self.signals.names:
            raise ValueError(f"the device has the units {self.signals.names}, not {signals.names}")
        with self._switch_lock:
            self._next_signals = signals

    def _take_new_signals(self) -> None:
        with self._switch_lock:
            signals, self._next_signals = self._next_signals, None
        self.signals, self.signal_position = signals, 0
        self.switched_at = self.counter
        if self._encoder is not None:  # drop the frames encoded ahead from the old signals
            self._encoder = SampleEncoder(signals, self._encoder.layout, 0, self.counter)

    def due_samples(self, now: float) -> list[tuple[int, bytes]]:
        """(counter, frame) of every sample whose deadline has passed."""
        if self._next_signals is not None:
            self._take_new_signals()
        out = []
        while self.measuring and self.next_deadline <= now:
            self._k += 1
            out.append(self._next_frame())
        return out

    def _next_frame(self) -> tuple[int, bytes]:
        counter, frame = self._encoder.next()
        self.counter = (counter + 1) % (1 << 16)
        self.signal_position = (self.signal_position + 1) % self.signals.n_frames
        return counter, frame

    def _start_measurement(self, now: float) -> None:
        self.state = "measurement"
        self._encoder = SampleEncoder(self.signals, self.layout(), self.signal_position, self.counter)
        self._t0, self._k = now, 0

    # -- messages -----------------------------------------------------------------

    def handle(self, msg: Message, now: float) -> list[bytes]:
        """The device's reply frames to one host message."""
        mid, bid = msg.mid, msg.bus_id
        if self.state == "booting":
            return []  # rebooting: the UART is not listening
        tracker = self._tracker(bid)
        if tracker is False:
            return [error_frame(0x04, bid)]
        if mid == MID.WAKE_UP_ACK:
            if self.state == "awaiting_wakeup_ack":
                self.state = "config"
            return []
        if mid == MID.GO_TO_CONFIG:
            self.state = "config"
            return [xm.ack(mid, bus_id=bid)]
        if mid == MID.RESET:
            self.state, self._event_at = "booting", now + self.reset_delay
            return [xm.ack(mid, bus_id=bid)]
        if mid == MID.REQ_DATA:
            if self.state == "measurement" and self.skip == 0xFFFF and not self.xbus_master:
                return [self._next_frame()[1]]
            return [error_frame(0x04, bid)]
        if self.state != "config":
            return [error_frame(0x04, bid)]  # config-only message in Measurement state [inferred]
        return config_reply(self, msg, tracker, now)

    def _tracker(self, bid: int):
        """None for the master, a tracker for BID k, False for a BID nobody has."""
        if bid == BID_MASTER:
            return None if self.xbus_master else self.trackers[0]
        if 1 <= bid <= len(self.trackers):
            return self.trackers[bid - 1]
        return False

    def set_output(self, tracker: VirtualTracker, mode: int | None = None, settings: int | None = None) -> int:
        """Store an output mode/settings if valid; returns an error code or 0."""
        new_mode = tracker.output_mode if mode is None else mode
        new_settings = tracker.output_settings if settings is None else settings
        try:
            device_fields(new_mode, new_settings)
        except ValueError:
            return 0x21
        tracker.output_mode, tracker.output_settings = new_mode, new_settings
        return 0

    def measurement_error(self) -> int:
        """Error code refusing GoToMeasurement with the present settings, or 0."""
        layout = self.layout()
        if layout.size > MAX_PAYLOAD:
            return 0x1A
        if self.enforce_bandwidth and frame_bits(layout.size) * self.rate_hz > self.baudrate:
            return 0x18
        return 0

    def baud_code(self) -> int:
        return BAUD_TO_CODE[self._pending_baud or self.baudrate]

    def set_pending_baud(self, code: int) -> bool:
        if code not in BAUD_CODES:
            return False
        self._pending_baud = BAUD_CODES[code]
        return True
