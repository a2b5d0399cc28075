"""``xmodal features FILE… --set {a,ahat,ghat} --out OUT.csv|.npz``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from app.core.features import FEATURE_SETS
from app.io.errors import MotionFileError

HELP = "compute the paper's feature sets (v_a, v_â, v_ĝ) per frame and write them as CSV or NPZ"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help="C3D, AMC or Xsens recording")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS),
                        help="a: 15-D accelerations; ahat: pitch/roll from acceleration; ghat: from orientation")
    parser.add_argument("--out", required=True, type=Path,
                        help="OUT.csv (one CSV per input when several) or OUT.npz (one array per input)")
    parser.add_argument("--skeleton", help="ASF skeleton for AMC files (default: found by name)")
    parser.add_argument("--placements", type=Path, help="sensor placement TOML (default: built-in HDM05)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places")
    parser.add_argument("--rate", type=float, help="sampling rate in Hz for files that do not state it")


def _features_of(path: str, args) -> tuple[np.ndarray, np.ndarray]:
    from app.core.features import feature_matrix
    from app.io.loader import load_motion, sensors_of
    from app.io.placements import read_placements
    from app.io.xsens_trial import load_device_mapping
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    motion = load_motion(path, skeleton=args.skeleton, rate=args.rate, mapping=mapping)
    placements = read_placements(args.placements) if args.placements else None
    recording = sensors_of(motion, placements)
    try:
        values = feature_matrix(recording, args.feature_set)
    except (KeyError, ValueError) as exc:
        raise MotionFileError(path, str(exc.args[0])) from None
    return recording.times, values


def write_csv(out: Path, times: np.ndarray, values: np.ndarray, names: list[str]) -> None:
    """CSV with a ``time`` column in seconds, then one column per feature; NaN as empty."""
    table = np.column_stack([times, values])
    with open(out, "w", encoding="utf-8", newline="") as handle:
        handle.write(",".join(["time"] + names) + "\n")
        for row in table:
            handle.write(",".join("" if not np.isfinite(v) else f"{v:.9g}" for v in row) + "\n")


def run(args: argparse.Namespace) -> int:
    from app.core.features import feature_names
    names = feature_names(args.feature_set)
    out: Path = args.out
    if out.suffix.lower() not in (".csv", ".npz"):
        print(f"xmodal: error: {out}: the output must end in .csv or .npz", file=sys.stderr)
        return 2
    results = {}
    for path in args.files:
        results[path] = _features_of(path, args)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".npz":
        arrays = {"names": np.array(names), "feature_set": np.array(args.feature_set)}
        for path, (times, values) in results.items():
            key = Path(path).stem
            arrays[key], arrays[f"{key}__time"] = values, times
        np.savez_compressed(out, **arrays)
        print(f"wrote {out} ({len(results)} feature matrices, {len(names)} columns)")
        return 0
    for path, (times, values) in results.items():
        target = out if len(results) == 1 else out.with_name(f"{out.stem}-{Path(path).stem}.csv")
        write_csv(target, times, values, names)
        print(f"wrote {target} ({values.shape[0]} frames x {values.shape[1]} features)")
    return 0
