"""``xmodal evaluate --benchmark reconstruction``: leave-one-actor-out reconstruction from five units on HDM05.

The runner and its report are in :mod:`app.experiments.reconstruction.benchmark`; this
module reads the arguments, the data and the caches, and prints the summary.
"""

from __future__ import annotations

from pathlib import Path


def add_arguments(parser) -> None:
    parser.add_argument("--motion-stride", type=int, default=1, metavar="N",
                        help="reconstruction: evaluate every Nth HDM05 cut motion (default all)")
    parser.add_argument("--subset-stride", type=int, default=4, metavar="N",
                        help="reconstruction: the sensor-subset table on every Nth motion (default 4)")
    parser.add_argument("--score-every", type=int, default=4, metavar="N",
                        help="reconstruction: score every Nth frame (all frames are reconstructed; default 4)")
    parser.add_argument("--no-subsets", action="store_true", help="reconstruction: skip the sensor-subset table")


def _root_positions(paths) -> list:
    """(T, 3) true global root positions (m) at 100 Hz of each motion file (the drift's truth)."""
    from app.io.loader import load_motion

    return [load_motion(p).in_units("m").resample(100.0).joint_positions[:, 0] for p in paths]


def run_reconstruction(args, progress, setup) -> int:
    from app.core.reconstruction import ReconstructionInputError
    from app.experiments.reconstruction.benchmark import run_benchmark
    from app.io.acclaim.asf import read_asf
    from app.io.errors import MotionFileError
    from app.io.placements import builtin_placements
    from app.io.reconstruction_store import cached_knowledge_base
    from app.paths import cache_dir

    if args.data is None:
        raise MotionFileError("--benchmark reconstruction", "needs --data DIR (the HDM05 folder with cut_amc/)")
    data = Path(args.data)
    if not any((data / "cut_amc").rglob("HDM_*_*_*_120.amc")):
        raise MotionFileError(data, "holds no HDM05 cut motions (expected cut_amc/<class>/HDM_<actor>_..._120.amc)")
    for name in ("motion_stride", "subset_stride", "score_every"):
        if getattr(args, name) < 1:
            raise MotionFileError(f"--{name.replace('_', '-')}", "must be a positive whole number")
    cache = cache_dir() / "reconstruction"
    try:
        lines = run_benchmark(data, cache, args.out, setup, seed=args.seed, motion_stride=args.motion_stride,
                              subset_stride=args.subset_stride, score_every=args.score_every,
                              subsets=not args.no_subsets, progress=progress,
                              load_kb=lambda paths: cached_knowledge_base(paths, cache, 100.0, progress=progress),
                              skeleton_of=lambda actor: read_asf(data / "asf" / f"HDM_{actor}.asf"),
                              roots_of=_root_positions, placements=builtin_placements("bones"))
    except ReconstructionInputError as exc:
        raise MotionFileError(data, str(exc)) from None
    for line in lines:
        print(line)
    print(f"wrote {Path(args.out) / 'reconstruction.md'} and reconstruction_scores.csv")
    return 0
