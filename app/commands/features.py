"""``xmodal features FILE… --set {a,ahat,ghat} --out OUT.csv|.npz``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from app.core.features.sets import FEATURE_SETS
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
    parser.add_argument("--sensors", help="comma-separated body places to compute the features on, in this "
                        "order (default: the paper's five: hip, lower arms, lower legs)")


def _features_of(path: str, args) -> tuple[np.ndarray, np.ndarray]:
    from app.core.features.pipeline import feature_matrix
    from app.io.loader import load_motion, sensors_of
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    motion = load_motion(path, skeleton=args.skeleton, rate=args.rate, mapping=mapping)
    placements = read_placements(args.placements) if args.placements else None
    recording = sensors_of(motion, placements)
    order = sensor_order(args)
    missing = [name for name in order if name not in recording.names]
    if missing:
        raise MotionFileError(path, partial_set_message(args.feature_set, order, recording.names, missing))
    try:
        values = feature_matrix(recording, args.feature_set, order)
    except (KeyError, ValueError) as exc:
        raise MotionFileError(path, str(exc.args[0])) from None
    return recording.times, values


def sensor_order(args) -> tuple[str, ...]:
    """The body places of ``--sensors`` (comma-separated), or the paper's five."""
    from app.core.placements import PAPER_SENSORS
    return tuple(s.strip() for s in args.sensors.split(",") if s.strip()) if args.sensors else PAPER_SENSORS


def partial_set_message(feature_set: str, order, names, missing) -> str:
    """One short line: which sensors the set needs, which the recording has, and what to do."""
    present = [name for name in order if name in names]
    has = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
    text = f"the {feature_set} features need {', '.join(order)}; it has {has or 'none'}"
    if present:
        return text + f"; missing {', '.join(missing)}: use --sensors {','.join(present)}"
    return text + "; name them by body place (--mapping FILE.toml) or choose with --sensors"


def output_names(paths: list[str]) -> list[str]:
    """One distinct name per input: its stem, with its folder's name in front where stems repeat
    (``A/x.c3d``, ``B/x.amc`` -> ``A-x``, ``B-x``), and ``-2``, ``-3`` after that if needed, so no
    input's features overwrite another's."""
    stems = [Path(p).stem for p in paths]
    names = [s if stems.count(s) == 1 else f"{Path(p).resolve().parent.name}-{s}" for p, s in zip(paths, stems)]
    out: list[str] = []
    for name in names:
        candidate, k = name, 1
        while candidate in out:
            k += 1
            candidate = f"{name}-{k}"
        out.append(candidate)
    return out


def write_csv(out: Path, times: np.ndarray, values: np.ndarray, names: list[str]) -> None:
    """CSV with a ``time`` column in seconds, then one column per feature; NaN as empty
    (written atomically: a reader never sees half a file)."""
    from app.io.atomic import atomic_write
    table = np.column_stack([times, values])
    with atomic_write(out, newline="") as handle:
        handle.write(",".join(["time"] + names) + "\n")
        for row in table:
            handle.write(",".join("" if not np.isfinite(v) else f"{v:.9g}" for v in row) + "\n")


def run(args: argparse.Namespace) -> int:
    from app.core.features.sets import feature_names
    order = sensor_order(args)
    names = feature_names(args.feature_set, order)
    out: Path = args.out
    if out.suffix.lower() not in (".csv", ".npz"):
        print(f"xmodal: error: {out}: the output must end in .csv or .npz", file=sys.stderr)
        return 2
    results = {}
    for path in args.files:
        results[path] = _features_of(path, args)
    from app.io.atomic import write_npz_atomic
    from app.io.safe_names import safe_token
    out.parent.mkdir(parents=True, exist_ok=True)
    keys = dict(zip(results, output_names(list(results))))
    if out.suffix.lower() == ".npz":
        arrays = {"names": np.array(names), "feature_set": np.array(args.feature_set)}
        for path, (times, values) in results.items():
            arrays[keys[path]], arrays[f"{keys[path]}__time"] = values, times
        write_npz_atomic(out, arrays, compressed=True)
        print(f"wrote {out} ({len(results)} feature matrices, {len(names)} columns: "
              f"{', '.join(keys.values())})")
        return 0
    for path, (times, values) in results.items():
        target = out if len(results) == 1 else out.with_name(f"{out.stem}-{safe_token(keys[path], limit=100)}.csv")
        write_csv(target, times, values, names)
        print(f"wrote {target} ({values.shape[0]} frames x {values.shape[1]} features)")
    return 0
