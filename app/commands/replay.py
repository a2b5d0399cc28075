"""``xmodal replay LOG --out DIR``: a raw Xbus log to MT Manager exports, with what it lacks."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "turn a raw Xbus log (.xbus) into one MT Manager export per sensor and report dropped/corrupted data"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", help="the .xbus raw log of a recording (or its folder)")
    parser.add_argument("--out", required=True, type=Path, help="folder for the exports (created)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping device ids to body places")
    parser.add_argument("--stem", help="start of the export file names (default: the log's name)")


def run(args: argparse.Namespace) -> int:
    from app.io.mtx.replay import log_path_of, replay_log
    from app.io.xsens.trial import load_device_mapping
    from app.io.safe_names import check_stem, stem_of
    from app.io.xsens.writer import write_mtmanager

    stem = check_stem(args.stem) if args.stem is not None else None  # refused before any work
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    path = log_path_of(args.log)
    result = replay_log(path, mapping)
    for line in result.report.lines():
        print(line)
    if result.recording is None:
        print("no sample to export")
        return 1
    for written in write_mtmanager(result.recording, args.out, stem=stem or stem_of(path)):
        print(f"export: {written}")
    return 0
