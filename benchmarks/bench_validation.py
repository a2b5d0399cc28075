"""The settings search of the validated HDM05 protocol against the naive search, same scores checked.

Both score the same grid slice by leave-one-actor-out on synthetic motions shaped
like the HDM05 database (three actors, eleven classes, 188 documents of 20-180
frames at 120 Hz, the paper's 15/10/10 feature columns):

* **xmodal** -- :func:`app.core.retrieval.validation.validate`: resampling cached
  per rate, ``none`` and ``n_plus_m`` from one DTW run per fold;
* **naive** (the peer: what a plain grid loop does) -- for every setting and fold,
  resample the raw features again and run DTW with that setting's normalization.

Rounds interleave the two; medians and spread are printed with the ratio and the
load average.  Run from the repository root::

    python benchmarks/bench_validation.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.core.retrieval.evaluation import evaluate  # noqa: E402
from app.core.features.library_rate import to_rate  # noqa: E402
from app.core.retrieval.ranking import all_distances  # noqa: E402
from app.core.retrieval.settings import BaseFeatures, Standardiser  # noqa: E402
from app.core.retrieval.validation import Motions, settings_grid, validate  # noqa: E402


def synthetic_database(seed: int = 0) -> Motions:
    rng = np.random.default_rng(seed)
    labels, actors, bases = [], [], []
    for actor in ("x", "y", "z"):
        for n in range(63 if actor != "z" else 62):
            label = n % 11
            length = int(rng.integers(80, 720))  # 120 Hz: 20-180 frames at 30 Hz
            t = np.linspace(0, 1, length)[:, None]
            sets = {"a": 3 * np.sin(2 * np.pi * (label + 1) * t + np.arange(15)) + rng.normal(0, 1, (length, 15)),
                    "ahat": 1.5 + 0.5 * np.cos(2 * np.pi * (label + 1) * t + np.arange(10)),
                    "ghat": 1.5 + 0.5 * np.sin(2 * np.pi * (label + 1) * t + np.arange(10))}
            labels.append(f"c{label}")
            actors.append(actor)
            bases.append(BaseFeatures(120.0, sets))
    return Motions(np.array(labels), np.array(actors), bases, bases)


def naive(grid, database: Motions) -> list[float]:
    """Every setting, every fold, from scratch."""
    scores = []
    for s in grid:
        folds = []
        for held_out in sorted(set(database.actors.tolist())):
            train = database.of_actors([a for a in set(database.actors.tolist()) if a != held_out])
            test = database.of_actors([held_out])

            def raw(bases):
                return [np.hstack([to_rate(b.sets[fs], b.rate, s.rate) for fs in s.sets]) for b in bases]
            d_raw, q_raw = raw(train.documents), raw(test.queries)
            std = Standardiser.fit(d_raw, s)
            matrix = all_distances([std.apply(x, s) for x in q_raw], [std.apply(x, s) for x in d_raw],
                                   band=s.band, normalization=s.normalization)
            folds.append(evaluate(matrix, test.labels, train.labels).mean_max_f)
        scores.append(float(np.mean(folds)))
    return scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    grid = [s for s in settings_grid() if s.sets == ("ghat",) and s.band_s is None and s.normalization != "path_length"
            and not s.feedback]  # the naive peer has no feedback
    database = synthetic_database()
    validate(grid[:2], database)  # compile the kernels outside the timing
    times = {"xmodal": [], "naive": []}
    for _ in range(args.rounds):
        fresh = synthetic_database()  # no resampling cache carried over between rounds
        start = time.perf_counter()
        ours = [c.score for c in validate(grid, fresh)]
        times["xmodal"].append(time.perf_counter() - start)
        start = time.perf_counter()
        theirs = naive(grid, synthetic_database())
        times["naive"].append(time.perf_counter() - start)
        np.testing.assert_allclose(ours, theirs, rtol=1e-6)
    med = {k: float(np.median(v)) for k, v in times.items()}
    print(f"{len(grid)} settings (v_ĝ, rates 30/15 Hz, standardisation, derivative, none/n_plus_m), 3 folds, "
          f"{len(database.labels)} documents; load average {os.getloadavg()[0]:.1f}")
    for k, v in times.items():
        print(f"{k:>7}: median {med[k]:.2f} s (spread {min(v):.2f}-{max(v):.2f} s over {len(v)} rounds)")
    print(f"ratio naive / xmodal: {med['naive'] / med['xmodal']:.2f}x (identical scores checked)")


if __name__ == "__main__":
    main()
