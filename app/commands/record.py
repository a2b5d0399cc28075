"""``xmodal record --port PORT --out NAME``: record MTx / Xbus Master data live."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

HELP = "record from an Xsens MTx or Xbus Master: raw log and one MT Manager export per sensor"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0, COM3, a simulator's pty, or "
                        "xmodalsim://demo (the built-in simulated Xbus Master, see xmodal simulate-mtx)")
    parser.add_argument("--out", required=True, type=Path, help="folder for the take (created); its name "
                                                                "starts every file name")
    parser.add_argument("--rate", type=float, default=100.0, help="sampling rate in Hz (default 100)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping device ids to body places "
                                                     "(see resources/devices/); default: named by device id")
    parser.add_argument("--baud", type=int, help="baud rate of the device (default: searched)")
    parser.add_argument("--duration", type=float, help="stop after this many seconds (default: Ctrl-C)")


def run(args: argparse.Namespace) -> int:
    from app.io.mtx.recorder import Recorder
    from app.io.xsens.trial import load_device_mapping

    mapping = load_device_mapping(args.mapping) if args.mapping else None
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    recorder = Recorder(args.port, args.out, rate=args.rate, mapping=mapping, baudrate=args.baud)
    if recorder.renamed:
        print(f"{args.out} holds a take already; recording into {recorder.out} instead (nothing is overwritten)",
              file=sys.stderr)
    # progress, like the lines that follow it: stdout (stderr holds only the one line of an error)
    print(f"{args.port}: connecting (the device is configured first; this takes a few seconds) …", flush=True)
    info = recorder.start()
    for line in info.lines():
        print(line, file=sys.stderr)
    print(f"recording into {recorder.log_path}; Ctrl-C stops", file=sys.stderr)
    live = sys.stderr.isatty()
    deadline = time.monotonic() + args.duration if args.duration else float("inf")
    last_print = 0.0
    while not stop.wait(0.25):
        status = recorder.poll()
        now = time.monotonic()
        if live:
            print("\r" + status.line(), end="", file=sys.stderr, flush=True)
        elif now - last_print >= 5.0:
            print(status.line(), file=sys.stderr, flush=True)
            last_print = now
        if status.ended or now >= deadline:
            break
    result = recorder.stop()
    if live:
        print("\r" + result.status.line(), file=sys.stderr)
    for line in result.lines():
        print(line)
    fault = _write_fault(recorder.session.failure if recorder.session else None, recorder.out)
    if fault:  # the disk filled (or went read-only) under the take: the user's to fix, one line, exit 2
        print(f"xmodal: error: {fault}", file=sys.stderr)
        return 2
    return 1 if result.status.ended and not result.exports else 0


def _write_fault(failure: Exception | None, out) -> str | None:
    """The one line for a capture stopped by a file it could not write, else None."""
    from app.io.errors import MotionFileError
    from app.io.write_faults import fault_message
    if failure is None:
        return None
    return fault_message(failure, out) or (str(failure) if isinstance(failure, MotionFileError) else None)
