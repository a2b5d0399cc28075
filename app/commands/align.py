"""``xmodal align REAL MOCAP``: line a real inertial recording up with the virtual sensors of a mocap take.

The settings (time offset, each unit's mounting) are fitted on frames that are
not scored: two folds by default, or ``--fit-window``, or ``--calibration``
(see :mod:`app.core.calibration`); every body place present in both is reported.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from app.io.errors import MotionFileError

HELP = ("find the time offset and sensor mountings between a real Xsens recording and a mocap take, "
        "and how well pitch, roll, accelerations and rates of turn agree on held-out frames")


RATES = {"none": False, "all": True, "agreeing": "agreeing"}
MOUNTING_DATA = {"none": "ĝ", "all": "ĝ and the rates of turn", "agreeing": "ĝ and the agreeing rates of turn"}


def window(text: str) -> tuple[float, float]:
    """``START:END`` in seconds (either may be empty: the start or end of the take)."""
    try:
        start, end = text.split(":")
        return (float(start) if start else 0.0, float(end) if end else float("inf"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:END in seconds, e.g. 11.19:20.74, got {text!r}") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("real", help="Xsens export, or a folder of the per-sensor exports of one trial")
    parser.add_argument("mocap", help="C3D or AMC of the same performance")
    parser.add_argument("--mapping", type=Path, help="TOML mapping device ids to body places (resources/devices); "
                                                     "default: proposed by matching the units to the virtual sensors")
    parser.add_argument("--placements", type=Path, help="sensor placement TOML for the mocap "
                                                        "(default: the built-in set the markers fit)")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC file (default: found by name)")
    parser.add_argument("--score-window", type=window, metavar="START:END",
                        help="seconds of the mocap take to score (default: all of it)")
    parser.add_argument("--fit-window", type=window, metavar="START:END",
                        help="fit offset and mountings on these seconds, score the rest of the score window "
                             "(default: two folds, each half of the score window fitted on the other)")
    parser.add_argument("--calibration", nargs=2, metavar=("REAL", "MOCAP"),
                        help="fit the mountings on a separate calibration trial (e.g. a static pose) "
                             "and score the whole score window")
    parser.add_argument("--rates", choices=("none", "all", "agreeing"), default="none",
                        help="fit the mountings on ĝ only (none, the default), on ĝ and all rates of turn, or on ĝ "
                             "and the rates where they agree (across the vertical, inliers of the ĝ fit)")
    parser.add_argument("--signal", choices=("gyr", "acc"), default="gyr",
                        help="magnitude signal to cross-correlate for the time offset (default: gyr)")
    parser.add_argument("--max-lag", type=float, default=2.0, help="largest offset searched, seconds (default 2)")


def _pair(args, real_path, mocap_path, mapping):
    """The real recording (named by body place) and the virtual sensors of the mocap take."""
    from app.core.inertial import InertialRecording
    from app.core.device_matching import propose_mapping
    from app.io.loader import load_motion, sensors_of
    from app.io.placements import read_placements

    real = load_motion(real_path, mapping=mapping)
    if not isinstance(real, InertialRecording):
        raise MotionFileError(real_path, "is not an inertial recording (give the Xsens export first)")
    virtual = sensors_of(load_motion(mocap_path, skeleton=args.skeleton),
                         read_placements(args.placements) if args.placements else None)
    proposed = None
    if not set(real.names) & set(virtual.names):
        try:
            proposed = propose_mapping(real, virtual, max_lag_s=args.max_lag)
        except ValueError as exc:
            raise MotionFileError(real_path, str(exc)) from None
        real = real.renamed({m.device: m.place for m in proposed})
    return real, virtual, proposed


def run(args: argparse.Namespace) -> int:
    # Imported here: scipy.signal alone costs ~0.5 s, which every `xmodal --help` would pay otherwise.
    from app.core.calibration import align_recordings, window_frames
    from app.core.comparison import markdown_table
    from app.io.xsens.trial import load_device_mapping

    mapping = load_device_mapping(args.mapping) if args.mapping else None
    real, virtual, proposed = _pair(args, args.real, args.mocap, mapping)
    if proposed:
        print("device mapping proposed by matching rate of turn and ĝ (pass --mapping to fix it):")
        for m in proposed:
            print(f"  {m.device} -> {m.place} (cost {m.cost:.2f})")
    try:
        score = window_frames(args.score_window, virtual.rate, virtual.n_frames)
        fit = window_frames(args.fit_window, virtual.rate, virtual.n_frames) if args.fit_window else None
        calibration = None
        if args.calibration:
            cal_real, cal_virtual, _ = _pair(args, args.calibration[0], args.calibration[1], mapping)
            calibration = (cal_real, cal_virtual)
        result = align_recordings(real, virtual, score=score, fit=fit, calibration=calibration,
                                  signal_kind=args.signal, max_lag_s=args.max_lag, with_rates=RATES[args.rates])
    except ValueError as exc:
        raise MotionFileError(args.real, str(exc)) from None
    print(f"protocol: {result.protocol}; mountings on {MOUNTING_DATA[args.rates]}")
    for k, fold in enumerate(result.folds, start=1):
        print(f"time offset (fit {k}): {fold.offset_s * 1000:.1f} ms (a real sample at t belongs to mocap time "
              f"t + offset; peak score {fold.offset_score:.2f})")
    print("\n".join(markdown_table(result.sensors)))
    unmatched = [n for n in real.names if n not in virtual.names]
    if unmatched:
        print(f"not compared (no virtual counterpart): {', '.join(unmatched)}")
    return 0
