"""``xmodal recognize (FILE | --port PORT) --library LIB --set a``: live recognition, printed as it runs.

The last ``--window`` seconds are ranked against the library's classes every
``--step`` seconds by the same :class:`~app.state.capture.recognizer.LiveRecognizer`
as the capture panel's "Live ranking" (streaming subsequence DTW, SPRING, over
snippets of the library's documents; a class's score is its best snippet's
cost per frame among the matches ending in the last 0.1 s).  From ``--port``
(a serial port or ``xmodalsim://demo?motion=walk,squat``) the device streams
live and each line is printed when its step is complete.  ``--replay`` plays a
recording (an Xsens trial folder or export, or any motion file) through the
simulated device at the pace it was recorded (``--speed`` times faster): the
same path as ``--port``, only the units are a recording's
(:class:`~app.state.capture.replay.ReplayDevice`); ``--level`` turns real units
strapped on at any angle into the library's sensor frames by their mean gravity.
A positional FILE is fed as fast as it is computed through the same causal
features as a device stream (:class:`~app.core.features.stream.StreamFeatures`);
``--level`` levels it on a running estimate of gravity (each frame by the frames
before it), and ``--level whole-take`` on the whole take's mean, with the
window's query features (zero-phase, :func:`~app.state.retrieval.query.build_query`): labelled
*offline*, as the future is used.

One line per step: seconds, what the step names -- a class only when its cost
per frame is under that class's threshold, calibrated on held-out demo
performers to hold 5 % false alarms (:mod:`app.state.capture.heldout`), else
"nothing known" with the best class, its cost and threshold -- then the best
classes' costs (``--no-reject``: the top class always, as before).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

from app.core.features.sets import FEATURE_SETS

#: New samples are fed this often (the window's worker too): a step's ranking waits at most this long for its poll.
POLL_S = 0.1
HELP = "recognise motions live from a device (or a recording played as a stream) against a library's classes"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", metavar="FILE", help="recording fed whole, as fast as computed: C3D, "
                                                                  "AMC, Xsens export or folder (or --port, --replay)")
    parser.add_argument("--port", help="recognise live from this serial port or xmodalsim:// URL instead")
    parser.add_argument("--replay", metavar="RECORDING", help="play this recording (Xsens trial folder or export, "
                                                             "C3D, AMC) as a live device instead")
    parser.add_argument("--speed", type=float, default=1.0, help="with --replay: times real time (default 1; the "
                                                                 "device rate must stay a valid MTx rate)")
    parser.add_argument("--level", type=_level, nargs="?", const=0.0, metavar="SECONDS|whole-take",
                        help="level the units by their mean gravity: with --replay over the first SECONDS "
                             "(standing still; no number or whole-take: the whole take); a FILE on a running "
                             "estimate (causal), or whole-take (offline)")
    parser.add_argument("--no-reject", action="store_true", help="name the top class at every step (no "
                                                                  "'nothing known' thresholds)")
    parser.add_argument("--library", required=True, type=Path, metavar="LIB", help="library made by xmodal index")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS))
    parser.add_argument("--window", type=float, default=3.0, help="seconds searched at each step (default 3)")
    parser.add_argument("--step", type=float, default=0.5, help="seconds between rankings (default 0.5)")
    parser.add_argument("--top", type=int, default=3, help="classes printed per line (default 3)")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC file (default: found by name)")
    parser.add_argument("--rate", type=float, default=100.0, help="device rate in Hz with --port (default 100)")
    parser.add_argument("--baud", type=int, help="baud rate with --port (default: searched)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping device ids to body places with --port "
                                                     "(default: by bus order, hip first), --replay or a FILE")
    parser.add_argument("--duration", type=float, help="with --port: stop after this many seconds (default: Ctrl-C;"
                                                       " --replay stops after one pass)")


WHOLE_TAKE = "whole-take"  # --level whole-take: a word, not a number, so no range check takes it for seconds


def _level(text: str) -> float | str:
    if text == WHOLE_TAKE:
        return WHOLE_TAKE
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"give seconds or whole-take, not {text!r}") from None


def _line(ranking, top: int, rate: float) -> str:
    """Seconds of stream ranked (up to the end of the newest frame), what the step names, the best classes' costs."""
    shown = "  ".join(f"{label} {score:.3g}" for label, score in ranking.classes[:top]) or "-"
    said = ranking.decision.text() if ranking.decision is not None else (ranking.top or "-")
    return f"{ranking.stream_s + 1 / rate:7.1f} s  {said}  | cost per frame: {shown}"


def _about(recognizer) -> str:
    """How to read the lines (printed once)."""
    if recognizer.rejection is None:
        return "score = cost per frame, not a confidence; the top class is named at every step"
    return (f"a class is named when its cost per frame is under its threshold (calibrated on "
            f"{recognizer.rejection.source}, {100 * recognizer.rejection.false_alarm:g} % false alarms), else "
            f"nothing known; costs are not confidences")


def run(args: argparse.Namespace) -> int:
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.state.capture.recognizer import RecognitionSettings

    sources = [x for x in (args.file, args.port, args.replay) if x is not None]
    if len(sources) != 1:
        raise MotionFileError(sources[0] if sources else "recognize",
                              "give either a FILE, --replay RECORDING or --port to read live")
    if args.port is not None and (args.speed != 1.0 or args.level is not None):
        raise MotionFileError(args.port, "--speed and --level go with --replay (--level also with a FILE)")
    if args.file is not None and args.speed != 1.0:
        raise MotionFileError(args.file, "a FILE is fed as fast as it is computed; --speed goes with --replay")
    if args.window <= 0 or args.step <= 0 or args.top < 1:
        raise MotionFileError(args.file or args.port, "--window and --step must be positive and --top at least 1")
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    settings = RecognitionSettings(window_s=args.window, step_s=args.step)
    if args.file is not None:
        return _replay(args, library, collection, settings)
    if args.port is not None:
        return _live(args, collection, settings, library.rate)
    return _replay_live(args, collection, settings, library.rate)


def _replay(args, library, collection, settings) -> int:
    """A FILE fed whole: causal (device-stream features, running levelling) or, --level whole-take, offline."""
    import numpy as np

    from app.io.errors import MotionFileError
    from app.io.xsens.trial import load_device_mapping
    from app.state.capture.recognition import prepare

    if args.level not in (None, 0.0, WHOLE_TAKE):
        raise MotionFileError(args.file, "a FILE is levelled on a running estimate (--level) or the whole take "
                                         "(--level whole-take); --level SECONDS goes with --replay")
    if args.level == WHOLE_TAKE:
        return _offline(args, library, collection, settings)
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    from app.io.mtx.signals import recording_signals
    signals = recording_signals(args.file, mapping=mapping, skeleton=args.skeleton, running=args.level is not None)
    try:
        recognizer = prepare(collection, library.rate, signals.rate, list(signals.names), settings,
                             reject=not args.no_reject)
    except ValueError as exc:
        raise MotionFileError(args.file, str(exc)) from None
    levelled = "; levelled on a running estimate of gravity" if args.level is not None else ""
    print(f"replaying {args.file} causally ({signals.n_frames / signals.rate:.1f} s at {signals.rate:g} Hz, "
          f"{', '.join(recognizer.sensors)}{levelled}) against {len(recognizer.snippets)} snippets of "
          f"{len(collection)} documents; last {args.window:g} s every {args.step:g} s; {_about(recognizer)}")
    for first in range(0, signals.n_frames, 10):  # device-sized blocks, as a live stream
        c = np.arange(first, min(first + 10, signals.n_frames))
        for ranking in recognizer.feed(c, signals.acc[c], signals.quat[c]):
            print(_line(ranking, args.top, library.rate))
    return 0


def _offline(args, library, collection, settings) -> int:
    """--level whole-take: the window's query of the FILE (whole-take levelling, zero-phase features), fed whole."""
    from app.state.capture.recognition import prepare
    from app.state.retrieval.query import QueryDescription, build_query, query_sequence

    description = QueryDescription("file", str(args.file), level=True, mapping=args.mapping, skeleton=args.skeleton)
    query = build_query(description, library.rate)
    stream = query_sequence(query, args.feature_set)
    recognizer = prepare(collection, library.rate, library.rate, query.sensors, settings, reject=not args.no_reject)
    shown = f"; {query.describe()}" if query.describe() else ""
    print(f"OFFLINE (levelled on the whole take's mean gravity, zero-phase features: not what a live stream "
          f"knows) {args.file}: {len(stream) / library.rate:.1f} s at {library.rate:g} Hz against "
          f"{len(recognizer.snippets)} snippets of {len(collection)} documents; last {args.window:g} s every "
          f"{args.step:g} s; {_about(recognizer)}{shown}")
    for ranking in recognizer.feed_frames(stream):
        print(_line(ranking, args.top, library.rate))
    return 0


def _replay_live(args, collection, settings, library_rate: float) -> int:
    from app.io.errors import MotionFileError
    from app.io.mtx.errors import MtxPortError
    from app.io.xsens.trial import load_device_mapping
    from app.state.capture.replay import ReplayDevice

    mapping = load_device_mapping(args.mapping) if args.mapping else None
    level = 0.0 if args.level == WHOLE_TAKE else args.level
    replay = ReplayDevice(args.replay, mapping=mapping, level_s=level, speed=args.speed, skeleton=args.skeleton)
    try:
        return _live(args, collection, settings, library_rate, replay)
    except MtxPortError as exc:  # the simulated link: name the recording, and what to change
        raise MotionFileError(args.replay, f"cannot be replayed at {args.speed:g}x: "
                                           f"{_what_fits(exc, replay, args)}") from None
    finally:
        replay.stop()


def _what_fits(exc, replay, args) -> str:
    """Why the simulated link refused, the --speed it carries (a valid MTx rate) and the --baud that would."""
    from app.io.mtx.session import LINK_HEADROOM, UPGRADE_BAUDRATES

    need, speed = getattr(exc, "need_bps", None), args.speed
    if need is None:
        return exc.problem + ("; choose a lower --speed" if speed > 1 else "")
    baud = args.baud or UPGRADE_BAUDRATES[-1]  # without --baud the link is raised as far as it goes
    per_sample = need / (replay.rate * speed)  # bits per sample of all units
    rates = [115200 / period for period in range(225, 65536)]  # the valid MTx rates, fastest first
    fits = next((r / replay.rate for r in rates if r <= replay.rate * speed and per_sample * r
                 <= LINK_HEADROOM * baud), None)
    faster = next((b for b in UPGRADE_BAUDRATES if need <= LINK_HEADROOM * b), None)
    text = (f"{replay.signals.acc.shape[1]} units at {replay.rate * speed:g} Hz need {need / 1000:.0f} kbit/s, "
            f"more than the simulated {baud} bd link carries")
    if fits:
        text += f"; --speed {fits:.3g} fits"
    if faster and faster > baud:
        text += f", or --baud {faster} carries {speed:g}x"
    return text



def _live(args, collection, settings, library_rate: float, replay=None) -> int:
    """From ``args.port``, or from ``replay`` (a ReplayDevice: its port, units and rate, one pass)."""
    from app.io.mtx.session import device_id_text
    from app.io.xsens.trial import load_device_mapping
    from app.state.capture import device as dev
    from app.state.capture.recognition import prepare, recognize_step
    from app.state.capture.replay import replay_step

    port = replay.port if replay is not None else args.port
    request_rate = replay.device_rate if replay is not None else args.rate
    session = dev.connect(dev.CaptureRequest(port, args.baud, None, request_rate))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        ids = [device_id_text(d) for d in session.info.device_ids]
        if replay is not None:
            mapping = replay.mapping()
        else:
            mapping = load_device_mapping(args.mapping) if args.mapping else dev.bus_order_mapping(session.info)
        places = [mapping.get(i, i) for i in ids]
        # a replay's sample k is at k / (the recording's rate), whatever pace the device plays it at
        rate = replay.rate if replay is not None else session.configuration.sample_rate_hz
        try:
            recognizer = prepare(collection, library_rate, rate, places, settings, reject=not args.no_reject)
        except ValueError as exc:
            raise dev.MtxPortError(port, str(exc)) from None
        source = (f"replaying {args.replay} ({replay.duration_s:.1f} s at {args.speed:g}x) through {port}"
                  if replay is not None else f"recognising live from {port}")
        print(f"{source} ({len(ids)} units: {', '.join(places)}; {rate:g} Hz) against "
              f"{len(recognizer.snippets)} snippets of {len(collection)} documents; last {args.window:g} s every "
              f"{args.step:g} s; {_about(recognizer)}; Ctrl-C stops", file=sys.stderr)
        first = replay.start_pass(session.buffer) if replay is not None else 0  # the recogniser is ready now
        deadline = time.monotonic() + args.duration if args.duration else float("inf")
        done = False
        poll = min(POLL_S, args.step / 2)
        while not done and not stop.wait(poll) and time.monotonic() < deadline:
            if replay is not None:
                rankings, done = replay_step(recognizer, session.buffer, first, replay.n_frames)
            else:
                rankings = recognize_step(recognizer, session.buffer)
            for ranking in rankings:
                print(_line(ranking, args.top, library_rate), flush=True)
            if session.ended:
                raise dev.MtxPortError(port, f"the device was lost ({session.ended})")
    finally:
        session.close()
    return 0
