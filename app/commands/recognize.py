"""``xmodal recognize (FILE | --port PORT) --library LIB --set a``: live recognition, printed as it runs.

The last ``--window`` seconds are ranked against the library's classes every
``--step`` seconds by the same :class:`~app.state.capture.recognizer.LiveRecognizer`
as the capture panel's "Live ranking" (streaming subsequence DTW, SPRING, over
snippets of the library's documents; a class's score is its best snippet's
cost per frame among the matches ending in the last 0.1 s).  From ``--port``
(a serial port or ``xmodalsim://demo?motion=walk,squat``) the device streams
live and each line is printed when its step is complete; a FILE is replayed
as a stream, as fast as it is computed.  One line per step: seconds, then the
best classes with their scores.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

from app.core.features import FEATURE_SETS

HELP = "recognise motions live from a device (or a recording played as a stream) against a library's classes"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", metavar="FILE", help="recording to replay: C3D, AMC, Xsens export or "
                                                                  "folder (or give --port)")
    parser.add_argument("--port", help="recognise live from this serial port or xmodalsim:// URL instead")
    parser.add_argument("--library", required=True, type=Path, metavar="LIB", help="library made by xmodal index")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS))
    parser.add_argument("--window", type=float, default=3.0, help="seconds searched at each step (default 3)")
    parser.add_argument("--step", type=float, default=0.5, help="seconds between rankings (default 0.5)")
    parser.add_argument("--top", type=int, default=3, help="classes printed per line (default 3)")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC file (default: found by name)")
    parser.add_argument("--rate", type=float, default=100.0, help="device rate in Hz with --port (default 100)")
    parser.add_argument("--baud", type=int, help="baud rate with --port (default: searched)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping device ids to body places with --port "
                                                     "(default: by bus order, hip first)")
    parser.add_argument("--duration", type=float, help="with --port: stop after this many seconds (default: Ctrl-C)")


def _line(ranking, top: int, rate: float) -> str:
    """Seconds of stream ranked (up to the end of the newest frame), then the best classes."""
    shown = "  ".join(f"{label} {score:.3g}" for label, score in ranking.classes[:top]) or "-"
    return f"{ranking.stream_s + 1 / rate:7.1f} s  {shown}"


def run(args: argparse.Namespace) -> int:
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.state.capture.recognizer import RecognitionSettings

    if (args.file is None) == (args.port is None):
        raise MotionFileError(args.file or "recognize", "give either a FILE to replay or --port to read live")
    if args.window <= 0 or args.step <= 0 or args.top < 1:
        raise MotionFileError(args.file or args.port, "--window and --step must be positive and --top at least 1")
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    settings = RecognitionSettings(window_s=args.window, step_s=args.step)
    if args.port is None:
        return _replay(args, library, collection, settings)
    return _live(args, library, collection, settings)


def _replay(args, library, collection, settings) -> int:
    from app.core.placements import PAPER_SENSORS
    from app.io.errors import MotionFileError
    from app.io.library.extract import file_features
    from app.state.capture.recognizer import LiveRecognizer

    extracted = file_features(args.file, (args.feature_set,), library.rate, skeleton=args.skeleton)
    if args.feature_set not in extracted.sequences:
        raise MotionFileError(args.file, extracted.skipped[args.feature_set])
    stream = extracted.sequences[args.feature_set]
    recognizer = LiveRecognizer(collection, library.rate, library.rate, PAPER_SENSORS, settings)
    print(f"replaying {args.file}: {len(stream) / library.rate:.1f} s at {library.rate:g} Hz against "
          f"{len(recognizer.snippets)} snippets of {len(collection)} documents; last {args.window:g} s every "
          f"{args.step:g} s (score = cost per frame)")
    for ranking in recognizer.feed_frames(stream):
        print(_line(ranking, args.top, library.rate))
    return 0


def _live(args, library, collection, settings) -> int:
    from app.io.mtx.session import device_id_text
    from app.io.xsens_trial import load_device_mapping
    from app.state.capture import device as dev
    from app.state.capture.recognition import prepare, recognize_step

    session = dev.connect(None, dev.CaptureRequest(args.port, args.baud, None, args.rate))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        ids = [device_id_text(d) for d in session.info.device_ids]
        mapping = load_device_mapping(args.mapping) if args.mapping else dev.bus_order_mapping(session.info)
        places = [mapping.get(i, i) for i in ids]
        rate = session.configuration.sample_rate_hz
        try:
            recognizer = prepare(None, collection, library.rate, rate, places, settings)
        except ValueError as exc:
            raise dev.MtxPortError(args.port, str(exc)) from None
        print(f"recognising live from {args.port} ({len(ids)} units: {', '.join(places)}; {rate:g} Hz) against "
              f"{len(recognizer.snippets)} snippets of {len(collection)} documents; last {args.window:g} s every "
              f"{args.step:g} s (score = cost per frame); Ctrl-C stops", file=sys.stderr)
        deadline = time.monotonic() + args.duration if args.duration else float("inf")
        while not stop.wait(args.step / 2) and time.monotonic() < deadline:
            for ranking in recognize_step(None, recognizer, session.buffer):
                print(_line(ranking, args.top, library.rate), flush=True)
            if session.ended:
                raise dev.MtxPortError(args.port, f"the device was lost ({session.ended})")
    finally:
        session.close()
    return 0
