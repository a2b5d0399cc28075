"""Live recognition's "nothing known" (issue 23): false alarms and hits on held-out demo performers.

    python benchmarks/bench_live_rejection.py [--set a] [--calibrate 21 22 23] [--measure 31 32 33]

The library is ``bench_live_recognition.py``'s (the demo performer's six classes, two 8 s clips each, performer
seeds 1..6 and 101..106).  Two cases:

* **4 classes** -- the library's rotate_arms, jumping_jack, squat and punch only: the performer walks between
  them (walk is not a class), and kick is a motion the library does not hold and the calibration never saw;
* **6 classes** -- the whole library (walk and kick are classes): only standing is negative.

The thresholds (:func:`app.state.capture.heldout.calibrate_on_demo`, 5 % false alarms on the calibration
updates) are calibrated on the ``--calibrate`` performers and measured on the ``--measure`` ones (never the
same; both other than the library's).  Each performer plays every library class, each followed by walking, then
the classes not in the library, every movement with standing still before and after (7 s each).  Per 0.5 s update
(the last 3 s ranked):

* false alarms -- % of the updates while standing or walking between motions that name a class (bar <= 5 %);
* hits -- % of the updates during a known motion, from 0.5 s after its start, that name it (bar >= 90 %);
* unknown -- % of the updates during a motion not in the library (kick) that name a class;

with the thresholds, and for comparison without them (the top class always named, as before issue 23).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))
CASES = {"4 classes": ("rotate_arms", "jumping_jack", "squat", "punch"),
         "6 classes": ("rotate_arms", "walk", "jumping_jack", "squat", "punch", "kick")}


def subset(collection, labels):
    from app.io.library.library import FeatureCollection
    keep = [k for k, r in enumerate(collection.records) if r.label in labels]
    return FeatureCollection(collection.feature_set, [collection.records[k] for k in keep],
                             [collection.sequences[k] for k in keep], collection.rate)


def tally(rankings_of_takes, labels, between, named):
    """Counts per kind: (updates, updates naming a class / the right class)."""
    from app.state.capture.heldout import update_truth
    counts = {"negative": [0, 0], "known": [0, 0], "unknown": [0, 0]}
    for take, rankings in rankings_of_takes:
        for ranking in rankings:
            truth = update_truth(take, ranking.stream_s, labels, between)
            if truth is None:
                continue
            kind, label = truth
            said = named(ranking)
            key = "negative" if kind in ("standing", "between") else kind
            counts[key][0] += 1
            counts[key][1] += (said == label) if kind == "known" else (said is not None)
    return counts


def stream_delay(take, feature_set: str, library_rate: float) -> tuple[float, float]:
    """Measured lag (s) of the streamed features behind the offline (zero-phase) ones of the same samples: the
    shift of the offline sequence that best matches the streamed one (1 ms steps, up to 0.2 s), and the stated
    :attr:`StreamFeatures.delay`."""
    from app.core.features.library_rate import to_rate
    from app.core.features.pipeline import sample_features
    from app.core.features.stream import StreamFeatures

    n = len(take.acc)
    offline = to_rate(sample_features(feature_set, take.acc, take.quat).reshape(n, -1), take.rate, library_rate)
    features = StreamFeatures(feature_set, take.rate, library_rate)
    streamed = np.vstack([features.push(np.arange(s, min(s + 10, n)), take.acc[s:s + 10], take.quat[s:s + 10])
                          for s in range(0, n, 10)])
    m = min(len(offline), len(streamed))
    t = np.arange(m) / library_rate
    grid = np.arange(0.0, 0.2, 0.001)
    errors = []
    for lag in grid:
        shifted = np.column_stack([np.interp(t - lag, t, offline[:m, j]) for j in range(offline.shape[1])])
        errors.append(np.mean((shifted[30:] - streamed[30:m]) ** 2))
    return float(grid[int(np.argmin(errors))]), float(features.delay)


def pct(pair) -> str:
    n, k = pair
    return f"{100 * k / n:5.1f} % ({k}/{n})" if n else "   -   (0)"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="a")
    parser.add_argument("--calibrate", type=int, nargs="+", default=[21, 22, 23])
    parser.add_argument("--measure", type=int, nargs="+", default=[31, 32, 33])
    parser.add_argument("--rest", type=float, default=None, help="RecognitionSettings.rest (default: its own)")
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    args = parser.parse_args()
    if set(args.calibrate) & set(args.measure):
        parser.error("the calibration and measurement performers must differ")
    from bench_live_recognition import demo_library

    from app.core.placements import PAPER_SENSORS
    from app.io.library import MotionLibrary
    from app.state.capture.heldout import calibrate_on_demo, run_take, takes_for
    from app.state.capture.recognizer import LiveRecognizer, RecognitionSettings

    library = MotionLibrary(demo_library())
    settings = RecognitionSettings() if args.rest is None else RecognitionSettings(rest=args.rest)
    print(f"library {demo_library()} (performers 1..6, 101..106), set {args.set}, rest {settings.rest:g}; "
          f"calibration performers {args.calibrate}, measurement performers {args.measure}; "
          f"load {os.getloadavg()[0]:.2f}")
    lag, stated = stream_delay(takes_for(CASES["4 classes"], args.measure[:1])[0], args.set, library.rate)
    print(f"stream delay: the streamed features lag the offline ones by {1e3 * lag:.0f} ms (measured, best shift "
          f"of performer {args.measure[0]}'s take); StreamFeatures.delay states {1e3 * stated:.0f} ms")
    for case in args.cases:
        labels = CASES[case]
        collection = subset(library.features(args.set), labels)
        between = () if "walk" in labels else ("walk",)
        exclude = tuple(c for c in ("kick",) if c not in labels)

        def make():
            return LiveRecognizer(collection, library.rate, 100.0, PAPER_SENSORS, settings)

        t0 = time.perf_counter()
        rejection = calibrate_on_demo(make, labels, seeds=args.calibrate, exclude=exclude)
        took = time.perf_counter() - t0
        print(f"\n{case} ({', '.join(labels)}); calibrated in {took:.1f} s on {rejection.updates} negative updates "
              f"({rejection.source}): {100 * rejection.measured:.1f} % false alarms there")
        print("  thresholds (cost per frame): " + ", ".join(f"{c} {t:.3g}" for c, t in rejection.thresholds.items()))
        runs = []
        for take in takes_for(labels, args.measure):
            recognizer = make()
            recognizer.rejection = rejection
            runs.append((take, run_take(recognizer, take)))
        with_t = tally(runs, labels, between, lambda r: r.named)
        without = tally(runs, labels, between, lambda r: r.top)
        negative = "standing" + (" or walking between motions" if between else "")
        print(f"  {'':34s} {'with thresholds':>22s}   {'top class always':>22s}   bar")
        print(f"  {'false alarms (' + negative + ')':34s} {pct(with_t['negative']):>22s}   "
              f"{pct(without['negative']):>22s}   <= 5 %")
        print(f"  {'hits (known motion after 0.5 s)':34s} {pct(with_t['known']):>22s}   "
              f"{pct(without['known']):>22s}   >= 90 %")
        if exclude:
            print(f"  {'named during kick (not in library)':34s} {pct(with_t['unknown']):>22s}   "
                  f"{pct(without['unknown']):>22s}   (nothing known is right)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
