"""``xmodal index DIR --out LIB``: build or update a motion library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.core.features.sets import FEATURE_SETS

HELP = "index a folder of C3D, ASF/AMC and Xsens recordings into a motion library (re-indexes only changes)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, metavar="DIR", help="folder of motion files (searched recursively)")
    parser.add_argument("--out", required=True, type=Path, metavar="LIB", help="library folder (created if new)")
    parser.add_argument("--rate", type=float,
                        help="common feature rate in Hz (default: the library's, 30 for a new library)")
    parser.add_argument("--sets", nargs="+", default=sorted(FEATURE_SETS), choices=sorted(FEATURE_SETS),
                        metavar="SET", help="feature sets to store (default: a ahat ghat)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places")
    parser.add_argument("--placements", type=Path, help="virtual-sensor placement TOML (default: built-in HDM05)")
    parser.add_argument("--quiet", action="store_true", help="print only failures and the summary")


def terminal_progress(quiet: bool = False):
    """A ``progress(done, total, message)`` printing one line per document to stderr."""
    def progress(done: int, total: int, message: str) -> None:
        if quiet and not message.startswith("failed"):
            return
        width = len(str(total))
        print(f"[{done:>{width}}/{total}] {message}", file=sys.stderr, flush=True)
    return progress


def run(args: argparse.Namespace) -> int:
    from app.io.library import index_folder
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping

    mapping = load_device_mapping(args.mapping) if args.mapping else None
    placements = read_placements(args.placements) if args.placements else None
    report = index_folder(args.folder, args.out, rate=args.rate, feature_sets=tuple(args.sets), mapping=mapping,
                          placements=placements, progress=terminal_progress(args.quiet))
    print(f"{args.out}: {report.summary()}; features at {report.rate:g} Hz")
    for path, problem in report.failed.items():
        print(f"  skipped {path}: {problem}")
    return 0
