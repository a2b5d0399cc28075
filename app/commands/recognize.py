"""``xmodal recognize FILE --library LIB --set a``: live recognition, replaying a recording as a stream.

The recording's features are fed to a streaming subsequence-DTW matcher
(SPRING, :mod:`app.core.dtw.spring`) with every library document as a template,
``--step`` seconds at a time; after each step the classes are ranked by their
best match within the last ``--window`` seconds and the running ranking is
printed, one line per step.  This is what the capture panel does while a
device previews or records.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from app.core.features import FEATURE_SETS

HELP = "recognise motions while a recording plays (streaming subsequence DTW against the library's classes)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="recording to replay: C3D, AMC, Xsens export or folder")
    parser.add_argument("--library", required=True, type=Path, metavar="LIB", help="library made by xmodal index")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS))
    parser.add_argument("--window", type=float, default=3.0, help="seconds searched at each step (default 3)")
    parser.add_argument("--step", type=float, default=0.5, help="seconds between rankings (default 0.5)")
    parser.add_argument("--top", type=int, default=3, help="classes printed per line (default 3)")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC file (default: found by name)")


def run(args: argparse.Namespace) -> int:
    from app.core.dtw.spring import StreamingMatcher
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.io.library.extract import file_features

    if args.window <= 0 or args.step <= 0 or args.top < 1:
        raise MotionFileError(args.file, "--window and --step must be positive and --top at least 1")
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    extracted = file_features(args.file, (args.feature_set,), library.rate, skeleton=args.skeleton)
    if args.feature_set not in extracted.sequences:
        raise MotionFileError(args.file, extracted.skipped[args.feature_set])
    stream = extracted.sequences[args.feature_set]
    rate = library.rate
    window = max(1, int(round(args.window * rate)))
    step = max(1, int(round(args.step * rate)))
    labels = [r.label or r.name for r in collection.records]
    matcher = StreamingMatcher(collection.sequences, labels, history=window)
    print(f"replaying {args.file}: {len(stream) / rate:.1f} s at {rate:g} Hz against {len(collection)} templates "
          f"of {len(set(labels))} classes; last {args.window:g} s every {args.step:g} s (score = cost per frame)")
    for start in range(0, len(stream), step):
        matcher.push(stream[start:start + step])
        ranking = matcher.ranking(window)[:args.top]
        shown = "  ".join(f"{r.label} {r.score:.3g}" for r in ranking) or "-"
        print(f"{matcher.samples / rate:7.1f} s  {shown}")
    return 0
