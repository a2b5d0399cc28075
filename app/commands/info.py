"""``xmodal info FILE…``: what a motion file holds."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from app.io.errors import MotionFileError

HELP = "describe motion files: format, frames, rate, duration, markers or sensors, gaps"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help="C3D, AMC, Xsens export (or a folder of them)")
    parser.add_argument("--skeleton", help="ASF skeleton for AMC files (default: found by name)")
    parser.add_argument("--rate", type=float, help="sampling rate in Hz for files that do not state it")


def _gap_summary(missing: np.ndarray, names) -> list[str]:
    """Lines about gaps given a (T, N) bool mask of missing samples."""
    if not missing.any():
        return ["gaps: none"]
    lines = [f"gaps: {missing.mean():.1%} of samples missing"]
    worst = np.argsort(missing.mean(axis=0))[::-1][:5]
    lines.append("  most missing: " + ", ".join(f"{names[i]} {missing[:, i].mean():.0%}"
                                                for i in worst if missing[:, i].any()))
    return lines


def _placements_line(labels) -> str:
    """Which built-in sensor placements the markers fit (marker-set recognition)."""
    from app.io.placement_choice import choose_placements, needs_message
    chosen = choose_placements(labels)
    if chosen is None:
        return "sensor placements: " + needs_message(labels, shown=4)
    return f"sensor placements: {chosen.name} ({len(chosen.names)} sensors: {', '.join(chosen.names)})"


def describe(motion) -> list[str]:
    """Human-readable lines describing ``motion``."""
    from app.core.inertial import InertialRecording
    from app.core.motion import MarkerMotion
    from app.io.loader import describe_kind
    prov = motion.provenance
    lines = [f"{prov.source}",
             f"  format: {prov.format} ({describe_kind(motion)})"]
    if prov.subject:
        lines.append(f"  subject: {prov.subject}")
    lines.append(f"  frames: {motion.n_frames} at {motion.rate:g} Hz, {motion.duration:.2f} s")
    if isinstance(motion, MarkerMotion):
        if motion.first_frame:
            lines.append(f"  first frame: {motion.first_frame}")
        declared = prov.details.get("declared_frames")
        if declared and declared > motion.n_frames:
            lines.append(f"  warning: the header declares {declared} frames but the file holds "
                         f"{motion.n_frames} (cut short?)")
        lines.append(f"  markers ({motion.n_markers}): {' '.join(motion.labels)}")
        outputs = prov.details.get("model_outputs") or {}
        if outputs:  # Plug-in Gait angles etc. stored as points: not positions, so not markers
            kinds = ", ".join(f"{kind}s" for kind in dict.fromkeys(outputs.values()))
            lines.append(f"  model outputs left out ({len(outputs)}; {kinds}): {' '.join(outputs)}")
        lines.append("  " + _placements_line(motion.labels))
        body = _gap_summary(motion.gaps, motion.labels)
    elif isinstance(motion, InertialRecording):
        sensors = [s.name + (f" [{s.device_id}]" if s.device_id and s.device_id != s.name else "")
                   for s in motion.sensors]
        lines.append(f"  sensors ({len(sensors)}): {', '.join(sensors)}")
        lines.append("  orientation: " + ("yes" if all(s.has_orientation for s in motion.sensors) else
                                          "missing for " + ", ".join(s.name for s in motion.sensors
                                                                     if not s.has_orientation)))
        missing = np.column_stack([~np.isfinite(s.acc).all(axis=1) for s in motion.sensors])
        body = _gap_summary(missing, motion.names)
        dropped = prov.details.get("dropped_samples")
        if isinstance(dropped, dict):  # per sensor in a trial
            dropped = ", ".join(f"{k} {v}" for k, v in dropped.items() if v)
        if dropped:
            body.append(f"  dropped samples (by sample counter): {dropped}")
    else:
        sk = motion.skeleton
        lines.append(f"  skeleton: {sk.provenance.source} ({sk.n_bones} bones)")
        body = _gap_summary(~np.isfinite(motion.joint_positions).all(axis=2), motion.labels)
    return lines + ["  " + line if not line.startswith("  ") else line for line in body]


def describe_skeleton(path: str) -> list[str]:
    """Lines describing an ASF skeleton file (it holds no motion)."""
    from app.io.acclaim.asf import read_asf
    sk = read_asf(path)
    height = sk.provenance.details.get("metres_per_unit")
    lines = [f"{path}", "  format: asf (skeleton, no motion: open one of its AMC files to see it move)",
             f"  bones ({sk.n_bones}): {' '.join(sk.names)}"]
    if height:
        lines.append(f"  length unit: {height:.6f} m per file unit")
    return lines


def run(args: argparse.Namespace) -> int:
    from app.io.loader import load_motion
    failures = 0
    for name in args.files:
        try:
            if name.lower().endswith(".asf"):
                print("\n".join(describe_skeleton(name)))
                continue
            motion = load_motion(name, skeleton=args.skeleton, rate=args.rate)
        except MotionFileError as exc:
            print(f"xmodal: error: {exc}", file=sys.stderr)
            failures += 1
            continue
        print("\n".join(describe(motion)))
    return 2 if failures else 0
