"""Per-frame cost of the reconstruction with and without the kinematic refinement, against the 10 ms of a 100 Hz frame.

Knowledge base actors bd + bk (cached like the evaluation's), input the realistic simulated units of actor dg's
first ``--motions`` motions, one frame at a time (``Reconstructor.push``, as live), single process::

    PYTHONPATH=$PWD XMODAL_CACHE=/tmp/xmcache python benchmarks/bench_reconstruction_refine.py \\
        --data ../shared/data/hdm05

``--config "name:key=value,..."`` (the syntax of ``tune_reconstruction.py``) adds a variant, e.g. the
acceleration residual ``--config "acc:acceleration_noise=1.0,acceleration_lag=50"``.
Prints the median and p90 ms per frame of each variant and the kinematic refinement's own share (``--prior
covariance``: and that pose prior's extra cost); say the machine's load beside the figures (timings on a loaded
machine are pessimistic).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

BUDGET_MS = 10.0  # one frame at 100 Hz


def main() -> None:
    from app.core.reconstruction import ReconstructionSettings, Reconstructor, SensorFrame
    from app.io.acclaim.asf import read_asf
    from app.io.placements import builtin_placements
    from reconstruction_split import HELD, TRAIN, load_tuning_split

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--motions", type=int, default=3)
    parser.add_argument("--config", action="append", default=[], help="an extra variant, name:key=value,...")
    parser.add_argument("--prior", choices=("covariance", "principal", "limbs"),
                        help="also time the kinematic refinement with this pose prior (shrinkage 0.5)")
    args = parser.parse_args()
    from tune_reconstruction import _config
    split = load_tuning_split(args.data)
    kb, queries, actors = split.kb, split.queries, split.actors
    train = kb.subset(np.flatnonzero(np.isin(actors[kb.motion], TRAIN)))
    held = split.held_out()[:args.motions]
    skeleton = read_asf(args.data / "asf" / f"HDM_{HELD}.asf")
    base = ReconstructionSettings()
    variants = {"with the kinematic refinement": base, "without it": replace(base, kinematic=False)}
    variants.update(_config(c) for c in args.config)
    if args.prior:
        variants[f"with the {args.prior} prior"] = replace(base, kinematic_prior_kind=args.prior,
                                                           kinematic_prior_shrinkage=0.5)
    times = {}
    for name, settings in variants.items():
        rec = Reconstructor(train, settings, skeleton=skeleton, placements=builtin_placements("bones"),
                            joints=False)
        per = []
        for i in held:
            names, acc, quat = queries[i]
            rec.reset()
            for t in range(len(acc)):
                start = time.perf_counter()
                rec.push(SensorFrame(names, acc[t], quat[t]))
                per.append(1000 * (time.perf_counter() - start))
        times[name] = np.array(per)
        print(f"{name:32s} median {np.median(per):6.2f} ms  p90 {np.percentile(per, 90):6.2f} ms per frame "
              f"({len(per)} frames); budget {BUDGET_MS:g} ms at 100 Hz: "
              f"{'within' if np.median(per) <= BUDGET_MS else 'OVER'}")
    extra = np.median(times["with the kinematic refinement"]) - np.median(times["without it"])
    print(f"the kinematic refinement's own cost: {extra:.2f} ms per frame (difference of the medians)")
    if args.prior:
        extra = np.median(times[f"with the {args.prior} prior"]) - np.median(times["with the kinematic refinement"])
        print(f"the {args.prior} prior's cost over the diagonal one: {extra:.2f} ms per frame")


if __name__ == "__main__":
    main()
