"""``xmodal demo --out DIR``: write the synthetic demo take (markers, MTx exports, ground truth)."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "write the built-in demo take: C3D markers, five simulated MTx exports and the ground truth"

def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, help="folder to write (default: print the cached copy's folder)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the performer and sensor noise")


def run(args: argparse.Namespace) -> int:
    from app.io.demo_files import ensure_demo_data, write_demo
    paths = write_demo(args.out, args.seed) if args.out else ensure_demo_data()
    print(f"demo take in {paths.folder}:")
    print(f"  markers     {paths.c3d}")
    print(f"  MTx exports {paths.xsens}{'/'}")
    print(f"  truth       {paths.truth}")
    print(f"  segments    {paths.segments}")
    return 0
