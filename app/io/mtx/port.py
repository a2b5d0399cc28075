"""Opening a serial port for an Xsens MTx or Xbus Master, with messages a person can act on.

The MTx speaks 8 data bits, no parity, 2 stop bits, no flow control; the Xbus
Master also needs RTS (and, as Xsens's CMT does, DTR) asserted
(``docs/mtx_protocol.md``, spec section 1).  pyserial does the work; this
module only turns its exceptions into :class:`~app.io.mtx.errors.MtxPortError`
texts that say what to do (for a permission problem: which group grants access).
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

import serial
from serial.tools import list_ports

from .errors import MtxPortError

#: Baud rates tried when looking for a device, in the order of Xsens's CMT port scan.
PROBE_BAUDRATES = (115200, 460800, 921600, 230400, 57600, 38400, 19200, 9600)


def frame_bits(payload_size: int) -> int:
    """Bits on the wire (8N2: 11 per byte) of one message carrying ``payload_size`` data bytes."""
    return 11 * (payload_size + (6 if payload_size >= 255 else 4) + 1)


def available_ports() -> list[str]:
    """Device paths of the serial ports the system lists (USB adapters, onboard UARTs)."""
    return sorted(p.device for p in list_ports.comports())


def _group_hint(path: str) -> str:
    """Which group owns ``path`` and how to join it (Linux: usually ``dialout``)."""
    try:
        import grp  # POSIX only; a permission problem on Windows never gets here

        group = grp.getgrgid(os.stat(path).st_gid).gr_name
    except (ImportError, OSError, KeyError):
        group = "dialout"
    return (f"your user may not open it; it belongs to the group '{group}': add yourself with "
            f"'sudo usermod -aG {group} $USER' and log in again")


def describe_open_error(path: str, exc: BaseException) -> str:
    """The problem text for a failed ``serial.Serial(path)``."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return _group_hint(path)
    if "://" in path:  # a pyserial URL: its handler says what is wrong
        return f"cannot be opened ({text})"
    if code == errno.ENOENT or "No such file" in text or not Path(path).exists():
        ports = available_ports()
        listing = ", ".join(ports) if ports else "none"
        return f"no such serial port (ports this system lists: {listing})"
    if code == errno.EBUSY or "busy" in text.lower():
        return "the port is in use by another program (MT Manager, another xmodal?)"
    return f"cannot be opened as a serial port ({text})"


def open_port(path: str, baudrate: int = 115200, *, timeout: float = 0.05,
              xbus_master_lines: bool = True) -> serial.Serial:
    """Open ``path`` at ``baudrate`` with 8N2 and no flow control.

    Parameters
    ----------
    path : str
        ``/dev/ttyUSB0``, ``COM3``, a pseudo-terminal, or a pyserial URL (``xmodalsim://demo``).
    baudrate : int
        bd.
    timeout : float
        Read timeout in seconds (the reader thread polls at this interval).
    xbus_master_lines : bool
        Assert RTS and DTR, which the Xbus Master needs and a standalone MTx ignores.

    Raises
    ------
    MtxPortError
        Naming the port and what to do.
    """
    try:
        port = serial.serial_for_url(path, baudrate=baudrate, bytesize=serial.EIGHTBITS,
                                     parity=serial.PARITY_NONE, stopbits=serial.STOPBITS_TWO,
                                     rtscts=False, dsrdtr=False, xonxoff=False, timeout=timeout,
                                     write_timeout=2.0, do_not_open=True)
        port.open()
    except (serial.SerialException, OSError, ValueError) as exc:
        raise MtxPortError(path, describe_open_error(path, exc)) from None
    if xbus_master_lines:
        try:
            port.rts = True
            port.dtr = True
        except (serial.SerialException, OSError):
            pass  # pseudo-terminals and some adapters have no modem lines; harmless for an MTx
    return port
