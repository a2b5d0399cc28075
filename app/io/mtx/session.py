"""A measuring session with one MTx or an Xbus Master with several MTx, over pyserial.

The host sequence of the spec (sections 4.1 and 4.2): open 8N2 (RTS/DTR on),
find the baud rate, GoToConfig, ReqDID (an Xbus Master is recognised by its
device-id type), InitBus for the Motion Trackers behind a Master, product
codes, firmware and Configuration; set outputs per Motion Tracker (BID k),
the period (bus-wide on a Master, with the skip factor on a standalone MTx);
raise the baud rate when the output would not fit the link; GoToMeasurement;
a :class:`~app.io.mtx.reader.StreamReader` thread fills a
:class:`~app.io.mtx.buffer.SampleBuffer`; GoToConfig to stop.  A raw log can
be attached to a measuring session and detached again (:meth:`MtxSession.attach`),
so a live preview turns into a recording without leaving Measurement state.
Settings change only in Config state: :meth:`MtxSession.configure` refuses
while measuring.  No Qt.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, replace
from typing import Callable

from app.io.xbus import messages as xm
from app.io.xbus.configuration import Configuration, decode_configuration, is_xbus_master_id
from app.io.xbus.constants import MID, OutputMode, OutputSettings, period_for_rate
from app.io.xbus.errors import InvalidPeriodError, XbusProtocolError, decode_error
from app.io.xbus.parser import XbusParser

from .buffer import SampleBuffer
from .errors import MtxDeviceError, MtxPortError
from .link import XbusLink
from .port import PROBE_BAUDRATES, frame_bits, open_port
from .reader import StreamMark, StreamReader

#: Calibrated acc/gyr/mag and orientation, the project's default output.
DEFAULT_MODE = OutputMode.CALIBRATED | OutputMode.ORIENTATION
#: Quaternion, float32; the sample counter is added on a standalone MTx only.
DEFAULT_SETTINGS = OutputSettings.ORIENTATION_QUATERNION | OutputSettings.FORMAT_FLOAT32
#: Faster links tried when the output does not fit (bits/s must stay under this share of the baud rate).
UPGRADE_BAUDRATES = (115200, 230400, 460800, 921600)
LINK_HEADROOM = 0.9


@dataclass(frozen=True)
class DeviceInfo:
    """What the device says about itself (after :meth:`MtxSession.read_device_info`)."""

    port: str
    baudrate: int
    master_id: int
    xbus_master: bool
    device_ids: tuple[int, ...]
    product_codes: tuple[str | None, ...]
    firmware: tuple[tuple[int, int, int] | None, ...]
    master_product_code: str | None
    master_firmware: tuple[int, int, int] | None
    configuration: Configuration

    def lines(self) -> list[str]:
        """A human description, one line per device."""
        kind = f"Xbus Master {self.master_id:08X} with {len(self.device_ids)} MTx" if self.xbus_master \
            else f"MTx {self.master_id:08X}"
        out = [f"{self.port}: {kind} at {self.baudrate} bd, {self.configuration.sample_rate_hz:g} Hz"]
        for k, (did, code, fw) in enumerate(zip(self.device_ids, self.product_codes, self.firmware), 1):
            firmware = ".".join(map(str, fw)) if fw else "?"
            out.append(f"  {k}: {did:08X} {code or '?'} firmware {firmware}")
        return out


class MtxSession:
    """One device on one port.

    Parameters
    ----------
    port : str
        Serial device (``/dev/ttyUSB0``, ``COM3``, a pty) or pyserial URL.
    baudrate : int, optional
        Known baud rate; by default the rates of :data:`PROBE_BAUDRATES` are tried.
    auto_baud : bool
        Raise the baud rate when the chosen output needs more than the link carries.

    Raises
    ------
    MtxPortError, MtxTimeoutError
        The port cannot be opened, or no device answers (naming what was tried).
    """

    def __init__(self, port: str, *, baudrate: int | None = None, auto_baud: bool = True,
                 probe_baudrates=PROBE_BAUDRATES):
        self.port_name = str(port)
        self.auto_baud = auto_baud
        bauds = (baudrate,) if baudrate else tuple(probe_baudrates)
        self._port = open_port(self.port_name, bauds[0])
        self.link = XbusLink(self._port, self.port_name)
        self.info: DeviceInfo | None = None
        self.configuration: Configuration | None = None
        self.configuration_payload: bytes | None = None
        self.layout = None
        self.reader: StreamReader | None = None
        self.buffer: SampleBuffer | None = None
        try:
            self.link.find_baudrate(bauds)
        except MtxPortError:
            self.close()
            raise

    # -- config state ----------------------------------------------------

    def _optional(self, frame: bytes, mid: int, what: str, decode):
        """A request some devices refuse (Error 0x04): None instead of an error."""
        try:
            return decode(self.link.request(frame, mid, what))
        except MtxDeviceError:
            return None

    def read_device_info(self) -> DeviceInfo:
        """Device ids, product codes, firmware and Configuration."""
        link = self.link
        master = xm.decode_device_id(link.request(xm.req_device_id(), MID.REQ_DID, "ReqDID"))
        is_xm = is_xbus_master_id(master)
        if is_xm:
            ids = xm.decode_init_bus_results(link.request(xm.init_bus(), MID.INIT_BUS, "InitBus", timeout=2.0))
            if not ids:
                raise MtxPortError(self.port_name, "the Xbus Master found no MTx on its bus; check the cables "
                                                   "and that the bus is powered")
        else:
            ids = (master,)
        master_code = self._optional(xm.req_product_code(), MID.REQ_PRODUCT_CODE, "ReqProductCode",
                                     xm.decode_product_code)
        master_fw = self._optional(xm.req_firmware_rev(), MID.REQ_FW_REV, "ReqFWRev", xm.decode_firmware_rev)
        if is_xm:
            codes = tuple(self._optional(xm.req_product_code(k), MID.REQ_PRODUCT_CODE, f"ReqProductCode (MTx {k})",
                                         xm.decode_product_code) for k in range(1, len(ids) + 1))
            fws = tuple(self._optional(xm.req_firmware_rev(k), MID.REQ_FW_REV, f"ReqFWRev (MTx {k})",
                                       xm.decode_firmware_rev) for k in range(1, len(ids) + 1))
        else:
            codes, fws = (master_code,), (master_fw,)
        config = self._read_configuration()
        self.info = DeviceInfo(self.port_name, link.baudrate, master, is_xm, tuple(ids), codes, fws,
                               master_code, master_fw, config)
        return self.info

    def _read_configuration(self) -> Configuration:
        msg = self.link.request(xm.req_configuration(), MID.REQ_CONFIGURATION, "ReqConfiguration")
        try:
            config = decode_configuration(msg)
        except XbusProtocolError as exc:
            raise MtxPortError(self.port_name, f"the device sent a Configuration this program cannot read "
                                               f"({exc})") from None
        self.configuration, self.configuration_payload = config, msg.payload
        return config

    def configure(self, rate_hz: float = 100.0, output_mode: int = DEFAULT_MODE,
                  output_settings: int = DEFAULT_SETTINGS) -> Configuration:
        """Set outputs and rate on every Motion Tracker; returns the new Configuration.

        On a standalone MTx the sample counter is switched on; behind an Xbus
        Master it is switched off (the Master sends the one counter, spec 4.2).
        """
        if self.measuring:
            raise MtxPortError(self.port_name, "the device is measuring; stop it (GoToConfig) before changing "
                                               "its settings")
        info = self.info or self.read_device_info()
        try:
            period = period_for_rate(rate_hz)
        except ValueError as exc:
            raise MtxPortError(self.port_name, str(exc)) from None
        ts = OutputSettings.TIMESTAMP_MASK
        link = self.link
        advice = "choose another output mode"
        if info.xbus_master:
            for k in range(1, len(info.device_ids) + 1):
                link.request(xm.set_output_mode(output_mode, k), MID.SET_OUTPUT_MODE,
                             f"SetOutputMode 0x{output_mode:04X} (MTx {k})", advice=advice)
                link.request(xm.set_output_settings(output_settings & ~ts, k), MID.SET_OUTPUT_SETTINGS,
                             f"SetOutputSettings 0x{output_settings & ~ts:08X} (MTx {k})", advice=advice)
        else:
            settings = (output_settings & ~ts) | OutputSettings.TIMESTAMP_SAMPLE_COUNTER
            link.request(xm.set_output_mode(output_mode), MID.SET_OUTPUT_MODE,
                         f"SetOutputMode 0x{output_mode:04X}", advice=advice)
            link.request(xm.set_output_settings(settings), MID.SET_OUTPUT_SETTINGS,
                         f"SetOutputSettings 0x{settings:08X}", advice=advice)
        try:
            link.request(xm.set_period(period), MID.SET_PERIOD, f"SetPeriod ({rate_hz:g} Hz, period {period})")
        except MtxDeviceError as exc:
            if isinstance(exc.device_error, InvalidPeriodError):
                raise MtxDeviceError(self.port_name, f"SetPeriod ({rate_hz:g} Hz)", exc.device_error,
                                     "choose another rate, e.g. 50, 100 or 120 Hz") from None
            raise
        if not info.xbus_master:
            link.request(xm.set_output_skip_factor(0), MID.SET_OUTPUT_SKIP_FACTOR, "SetOutputSkipFactor 0")
        config = self._read_configuration()
        try:
            self.layout = config.mtdata_layout()
        except (XbusProtocolError, ValueError) as exc:
            raise MtxPortError(self.port_name, f"the device's configuration is not supported ({exc})") from None
        self._fit_link(config)
        return config

    def _fit_link(self, config: Configuration) -> None:
        need = frame_bits(self.layout.size) * config.sample_rate_hz
        if need <= LINK_HEADROOM * self.link.baudrate:
            return
        faster = [b for b in UPGRADE_BAUDRATES if need <= LINK_HEADROOM * b]
        if not self.auto_baud or not faster:
            error = MtxPortError(self.port_name, f"{len(config.devices)} MTx at {config.sample_rate_hz:g} Hz need "
                                                 f"{need / 1000:.0f} kbit/s, more than {self.link.baudrate} bd "
                                                 f"carry; lower the rate or the outputs"
                                                 + ("" if faster else " (921600 bd is the maximum)"))
            error.need_bps, error.baudrate = need, self.link.baudrate  # what would fit (xmodal recognize --speed)
            raise error
        self.link.change_baudrate(faster[0])
        if self.info is not None:
            self.info = replace(self.info, baudrate=self.link.baudrate, configuration=self.configuration)

    # -- measurement -----------------------------------------------------

    def start(self, raw_sink: Callable[[bytes], None] | None = None, tick: Callable[[], None] | None = None,
              keep: int = 6000, collect: bool = True) -> SampleBuffer:
        """GoToMeasurement and start the reader thread; returns the buffer it fills.

        ``collect=False`` (a preview): samples are kept for ``snapshot`` only
        until a recording :meth:`attach`-es.
        """
        if self.layout is None:
            self.configure()
        self.link.discard_input()
        self.buffer = SampleBuffer(self.layout.n_devices, keep=keep, collect=collect)
        self.reader = StreamReader(self._port, self.layout, self.buffer, XbusParser(), raw_sink, tick)
        self.reader.start()
        self.link.send(xm.go_to_measurement())
        reply = self.reader.wait_for(MID.GO_TO_MEASUREMENT, 1.0)
        if reply is None or reply.mid == MID.ERROR:
            self.reader.stop()
            if reply is not None:
                raise MtxDeviceError(self.port_name, "GoToMeasurement", decode_error(reply),
                                     "lower the rate or the outputs")
            raise MtxPortError(self.port_name, "no acknowledgement of GoToMeasurement within 1 s")
        return self.buffer

    @property
    def measuring(self) -> bool:
        return self.reader is not None and self.reader.is_alive()

    def attach(self, raw_sink: Callable[[bytes], None], tick: Callable[[], None] | None = None) -> StreamMark:
        """Send the running stream to ``raw_sink`` and collect samples for ``drain`` from the next frame on."""
        if self.ended or not self.measuring:
            raise MtxPortError(self.port_name, f"the device is not measuring ({self.ended or 'not started'}); "
                                               "connect again")
        return self.reader.attach(raw_sink, tick)

    def detach(self) -> StreamMark:
        """End what :meth:`attach` began after the last complete frame; measuring goes on."""
        return self.reader.detach()

    @property
    def ended(self) -> str | None:
        """Why measuring stopped on its own (the port vanished), or None."""
        return None if self.reader is None else self.reader.ended

    @property
    def failure(self) -> Exception | None:
        """The exception that stopped measuring (the raw log could not be written, say), or None."""
        return None if self.reader is None else self.reader.failure

    def stop(self) -> None:
        """GoToConfig (unless the port is gone), then end the reader thread."""
        reader = self.reader
        if reader is None:
            return
        if reader.is_alive() and reader.ended is None:
            for _ in range(3):
                try:
                    self.link.send(xm.go_to_config())
                except MtxPortError:
                    break
                if reader.wait_for(MID.GO_TO_CONFIG, 0.3) is not None:
                    break
        reader.stop()

    def close(self) -> None:
        """Stop measuring and close the port (idempotent)."""
        try:
            self.stop()
        finally:
            try:
                self._port.close()
            except Exception:  # a vanished port may fail to close; nothing left to save
                pass

    def __enter__(self) -> "MtxSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def device_id_text(device_id: int) -> str:
    """``00300A10``: how Xsens prints device ids (file names, mappings)."""
    return struct.pack(">I", device_id).hex().upper()
