"""Time-stretched excerpts of the HDM05 full takes: ranked first with their true extent, per rule and tempo.

    python benchmarks/bench_excerpt_tempo.py [--data ../shared/data] [--per-take 3]

For v_a and v_ĝ, 4 s excerpts of the full takes (``app.experiments.excerpt_tempo``: the
features resampled in time to 1/3x, 1/2x, 1x, 2x and 3x) are searched among all the takes
under the six rules (tempo 1/2x-2x or 1/3x-3x; accumulated, normalised by n + L, or per query frame).  Printed
per feature set, rule and speed: how many excerpts have the true one ranked first with
start and end within 0.25 s, and the median start and end error of the first hit (s).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.core.dtw.excerpt.rule import ExcerptRule  # noqa: E402
from app.core.dtw.excerpt.search import ExcerptDocuments  # noqa: E402
from app.experiments.excerpt_tempo import (RATE, SPEEDS, excerpt_starts, search_stretched,  # noqa: E402
                                           take_features)

RULES = [ExcerptRule(t, c) for t in (2, 3) for c in ("accumulated", "normalized", "per-frame")]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "data")
    parser.add_argument("--per-take", type=int, default=3)
    parser.add_argument("--features", default="a,ghat")
    args = parser.parse_args()
    t0 = time.perf_counter()
    for fs in args.features.split(","):
        names, seqs = take_features(args.data / "hdm05", fs)
        documents = ExcerptDocuments(seqs)
        excerpts = excerpt_starts(seqs, args.per_take)
        print(f"\nv_{fs}: {len(seqs)} takes ({', '.join(names)}), {sum(map(len, seqs))} frames at {RATE:g} Hz; "
              f"{len(excerpts)} excerpts of 4 s")
        print(f"{'rule':<40} " + " ".join(f"{s:>5.2f}x: first  err s/e (s)  " for s in SPEEDS))
        for rule in RULES:
            cells = []
            for speed in SPEEDS:
                outcomes = [search_stretched(documents, seqs, d, a, speed, rule)[1] for d, a in excerpts]
                right = sum(o.right for o in outcomes)
                errs = [(abs(o.hit.start - o.start) / RATE, abs(o.hit.end - o.end) / RATE) for o in outcomes
                        if o.hit is not None and o.hit.document == o.document]
                es, ee = (np.median([e[i] for e in errs]) if errs else np.nan for i in (0, 1))
                cells.append(f"{right:>2}/{len(outcomes):<2}  {es:5.2f}/{ee:<5.2f}")
            print(f"{rule.describe():<40} " + " ".join(f"{c:<27}" for c in cells))
    print(f"\n{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
