"""``xmodal export-sensors FILE --out DIR``: (virtual) sensors of any motion as MT Manager exports."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "write the (virtual) sensors of a C3D, AMC or Xsens file as MT Manager text exports, one per sensor"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="C3D, AMC or Xsens recording (or a folder of Xsens exports)")
    parser.add_argument("--out", required=True, type=Path, help="folder for the exports (created)")
    parser.add_argument("--skeleton", help="ASF skeleton for AMC files (default: found by name)")
    parser.add_argument("--placements", type=Path, help="sensor placement TOML (default: the built-in set the markers fit, e.g. Vicon segments)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places")
    parser.add_argument("--rate", type=float, help="resample to this rate in Hz (default: the file's)")
    parser.add_argument("--stem", help="start of the file names (default: the input's name)")


def run(args: argparse.Namespace) -> int:
    from app.io.loader import load_motion, sensors_of
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping
    from app.io.safe_names import check_stem, stem_of
    from app.io.xsens.writer import write_mtmanager

    stem = check_stem(args.stem) if args.stem is not None else stem_of(args.file)  # before any work
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    motion = load_motion(args.file, skeleton=args.skeleton, mapping=mapping)
    recording = sensors_of(motion, read_placements(args.placements) if args.placements else None)
    if args.rate:
        recording = recording.resample(args.rate)
    for written in write_mtmanager(recording, args.out, stem=stem):
        print(f"export: {written}")
    return 0
