"""``xmodal simulate-mtx``: a virtual MTx or Xbus Master on a pseudo-terminal."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

HELP = ("serve a simulated Xsens MTx (or an Xbus Master with several MTx) on a pseudo-terminal for other "
        "programs (Linux, macOS); inside xmodal the port xmodalsim://demo is the same simulator on every OS")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--motion", help="C3D, AMC or Xsens file whose (virtual) sensors the units measure "
                                         "(default: the demo performer)")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC motion (default: found by name)")
    parser.add_argument("--sensors", type=int, default=5,
                        help="number of MTx: 1 = a standalone MTx, more = behind an Xbus Master (default 5)")
    parser.add_argument("--rate", type=float, default=100.0, help="stored sampling rate in Hz (default 100)")
    parser.add_argument("--baud", type=int, default=115200, help="stored baud rate (default 115200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise model")
    parser.add_argument("--no-noise", action="store_true", help="virtual sensors without the MTx noise model")
    parser.add_argument("--mapping-out", type=Path,
                        help="where to write the device-id -> body-place mapping (default: beside the port "
                             "in the temporary folder, printed)")
    parser.add_argument("--corrupt", type=float, default=0.0, help="fraction of MTData frames to corrupt")
    parser.add_argument("--lose", type=float, default=0.0, help="fraction of MTData frames to lose")
    parser.add_argument("--duration", type=float, help="stop after this many seconds (default: until Ctrl-C)")


def run(args: argparse.Namespace) -> int:
    import tempfile

    from app.io.mtx.faults import FaultPlan
    from app.io.mtx.pty_server import PtySimulator, pty_supported
    from app.io.mtx.signals import load_signals
    from app.io.mtx.simulator import VirtualDevice
    from app.io.xbus.constants import period_for_rate

    if not pty_supported():
        print("xmodal: error: simulate-mtx serves the simulator on a pseudo-terminal, which this system does not "
              "have (Linux and macOS do); xmodal itself reaches the same simulator as the port xmodalsim://demo "
              "(e.g. xmodal record --port xmodalsim://demo --out TAKE, or the capture panel's demo device)",
              file=sys.stderr)
        return 2
    try:
        period_for_rate(args.rate)
    except ValueError as exc:
        print(f"xmodal: error: {exc}", file=sys.stderr)
        return 2
    signals = load_signals(args.motion, args.rate, args.sensors, noise=not args.no_noise, seed=args.seed,
                           skeleton=args.skeleton)
    device = VirtualDevice(signals, baudrate=args.baud)
    device.period = period_for_rate(args.rate)
    faults = FaultPlan.random(10_000_000, args.corrupt, args.lose, seed=args.seed) \
        if args.corrupt or args.lose else FaultPlan()
    mapping_path = args.mapping_out or Path(tempfile.mkdtemp(prefix="xmodal-sim-")) / "simulated_mtx.toml"
    mapping_path.write_text(device.mapping_toml(), encoding="utf-8")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    with PtySimulator(device, faults) as sim:
        kind = f"Xbus Master with {signals.n_sensors} MTx" if device.xbus_master else "standalone MTx"
        print(f"port: {sim.port}", flush=True)
        print(f"{kind}, {args.rate:g} Hz, {args.baud} bd, motion: {signals.source}")
        print(f"mapping: {mapping_path}  ({', '.join(f'{k}={v}' for k, v in device.mapping().items())})")
        print(f"record with: xmodal record --port {sim.port} --mapping {mapping_path} --out TAKE")
        print("Ctrl-C stops the simulator.", flush=True)
        stop.wait(args.duration)
        made, written = sim.samples_made, sim.samples_written
    print(f"simulator stopped: {made} samples made, {written} written", file=sys.stderr)
    return 0
