"""How far the causal mounting estimate ends from the true simulated mounting, per unit (tuning split, fold dg).

Knowledge base bd + bk; the first ``N`` of every third motion of dg, simulated with the error ``KINDS``
(``tune_reconstruction.py --errors``; seed 0 as the tuning split); per config the mean angle (degrees) between
the estimate at the end of each take and the drawn mounting (identity when ``mounting`` is not among the
kinds).  The "mount angle" row is that of the identity (no estimate)::

    PYTHONPATH=$PWD XMODAL_CACHE=/tmp/xmcache python benchmarks/mounting_estimate_check.py 6 \\
        mounting,placement,wobble,residuals,noise "default:" "robust 10:mounting_robust=10"
"""

import sys
from pathlib import Path

import numpy as np

from reconstruction_split import load_tuning_split, partial_setup
from tune_reconstruction import _config


def main() -> None:
    from app.core.reconstruction import Reconstructor
    from app.core.retrieval.simulation import simulate_mtx
    from app.io.acclaim.asf import read_asf
    from app.io.loader import load_motion, sensors_of
    from app.io.placements import builtin_placements

    count, kinds, configs = int(sys.argv[1]), tuple(sys.argv[2].split(",")), dict(_config(c) for c in sys.argv[3:])
    data = Path("../shared/data/hdm05")
    split = load_tuning_split(data)
    sub = split.kb.subset(np.flatnonzero(np.isin(split.actors[split.kb.motion], ("bd", "bk"))))
    setup, placements = partial_setup(data, kinds), builtin_placements("bones")
    skeleton = read_asf(data / "asf" / "HDM_dg.asf")

    def angles(a, b):
        return np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0, 1)))

    found, raw = {name: [] for name in configs}, []
    for i in split.held_out("dg")[::3][:count]:
        recording, mounting = simulate_mtx(sensors_of(load_motion(split.paths[i])),
                                           np.random.default_rng(np.random.SeedSequence([0, i])), setup)
        names = recording.names
        acc = np.stack([t.acc for t in recording.sensors], 1)
        quat = np.stack([t.quat for t in recording.sensors], 1)
        truth = np.stack([mounting[n][0] if "mounting" in kinds else [1.0, 0, 0, 0] for n in names])
        raw.append(angles(truth, np.array([1.0, 0, 0, 0])))
        for name, settings in configs.items():
            rec = Reconstructor(sub, settings, skeleton=skeleton, placements=placements, joints=False)
            rec.reconstruct(names, acc, quat)
            found[name].append(angles(rec.kinematic.mounting.rotations(), truth))
    print(f"units {', '.join(names)}; {len(raw)} motions of dg; errors {','.join(kinds)}")
    print(f"{'mount angle (identity)':28s} {np.round(np.mean(raw, 0), 1)} mean {np.mean(raw):.2f}°")
    for name, values in found.items():
        print(f"{name:28s} {np.round(np.mean(values, 0), 1)} mean {np.mean(values):.2f}°")


if __name__ == "__main__":
    main()
