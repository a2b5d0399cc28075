"""``xmodal evaluate --benchmark reconstruction``: the HDM05 leave-one-actor-out run and its report.

One run, written to ``OUT/reconstruction.md`` and ``OUT/reconstruction_scores.csv``:

1. the main table: five units, orientation + acceleration, every HDM05 cut
   motion (or every ``motion_stride``-th), each held-out actor against the
   others' knowledge base, with the baselines (mean pose, nearest frame,
   blend, oracle) on the same frames, per class and overall;
2. the sensor-subset table (:data:`SUBSETS`, orientation + acceleration and
   acceleration only) on every ``subset_stride``-th motion, and its figure
   ``OUT/reconstruction_subsets.png``.
"""

from __future__ import annotations

import csv
import io
import time
from collections import defaultdict
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from app.core.reconstruction import ReconstructionSettings
from app.experiments.reconstruction.queries import simulated_units
from app.experiments.reconstruction.runner import run_loao
from app.io.atomic import write_text_atomic

SUBSETS = {"5 units": ("hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", "right_lower_leg"),
           "4 units (lower arms + lower legs)": ("left_lower_arm", "right_lower_arm", "left_lower_leg",
                                                "right_lower_leg"),
           "3 units (hip, right lower arm, left lower leg)": ("hip", "right_lower_arm", "left_lower_leg"),
           "2 units (right lower arm, left lower leg)": ("right_lower_arm", "left_lower_leg")}
METHODS = ("reconstruction", "blend", "nearest", "oracle", "mean pose")


def aggregate(scores, config: str, key=lambda s: "overall") -> dict:
    """{(group, method): (position cm, angle deg, jitter m/s³, ms/frame, frames)}, frame-weighted."""
    acc = defaultdict(lambda: [0, 0.0, 0.0, [], []])
    for s in scores:
        if s.config not in (config, "baseline"):
            continue
        a = acc[(key(s), s.method)]
        a[0] += s.frames
        a[1] += s.position_sum
        a[2] += s.angle_sum
        a[3].append(s.jitter)
        a[4].append(s.ms_per_frame)
    out = {}
    for k, (n, pos, ang, jit, ms) in acc.items():
        finite_j, finite_ms = [j for j in jit if np.isfinite(j)], [m for m in ms if np.isfinite(m)]
        out[k] = (100 * pos / n, np.degrees(ang / n), np.mean(finite_j) if finite_j else float("nan"),
                  np.mean(finite_ms) if finite_ms else float("nan"), n)
    return out


def run_benchmark(data: Path, cache: Path, out: Path, setup, *, seed: int = 0, settings=None,
                  motion_stride: int = 1, subset_stride: int = 4, score_every: int = 4, subsets: bool = True,
                  load_kb=None, skeleton_of=None, roots_of=None, placements=None, progress=None) -> list[str]:
    """Run the evaluation; returns the summary lines (also at the top of the report)."""
    settings = settings or ReconstructionSettings()
    paths = sorted((Path(data) / "cut_amc").rglob("HDM_*_*_*_120.amc"))
    kb = load_kb(paths)
    queries = simulated_units(paths, setup, seed, cache, progress=progress)
    skeletons = {a: skeleton_of(a) for a in sorted(set(kb.motion_actors))}
    start = time.perf_counter()
    motions = range(0, len(paths), motion_stride)
    roots = roots_of([paths[i] for i in motions]) if roots_of is not None else None
    roots = None if roots is None else dict(zip(motions, roots))
    main = run_loao(kb, skeletons, queries, {"5 units": settings}, motions=motions, score_every=score_every,
                    placements=placements, roots=roots, progress=progress)
    main_s = time.perf_counter() - start
    subset_scores = []
    if subsets:
        configs = {}
        for name, units in SUBSETS.items():
            configs[f"{name}, orientation + acceleration"] = replace(settings, sensors=units)
            configs[f"{name}, acceleration only"] = replace(settings, sensors=units, acceleration_only=True)
        subset_scores = run_loao(kb, skeletons, queries, configs, motions=range(0, len(paths), subset_stride),
                                 baselines=True, score_every=score_every, placements=placements,
                                 progress=progress)
    lines = _report(kb, main, subset_scores, settings, setup, seed, motion_stride, subset_stride, score_every,
                    main_s, len(paths))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "reconstruction.md", "\n".join(lines) + "\n")
    write_text_atomic(out / "reconstruction_scores.csv", _csv(main + subset_scores))
    if subset_scores:
        write_subset_figure(subset_scores, out / "reconstruction_subsets.png")
    return lines


def write_subset_figure(subset_scores, path: Path) -> Path:
    """The subset figure (:mod:`app.experiments.reconstruction.figure`) of the subset table's scores."""
    from app.experiments.reconstruction.figure import subset_figure

    rows = []
    for name in SUBSETS:
        both = aggregate(subset_scores, f"{name}, orientation + acceleration")
        acc = aggregate(subset_scores, f"{name}, acceleration only")
        rows.append((name, both[("overall", "reconstruction")][0], acc[("overall", "reconstruction")][0],
                     both[("overall", "nearest")][0], acc[("overall", "nearest")][0]))
    base = aggregate(subset_scores, "baseline")
    return subset_figure(rows, base[("overall", "oracle")][0], base[("overall", "mean pose")][0], path)


def _csv(scores) -> str:
    buffer = io.StringIO()
    rows = [asdict(s) for s in scores]
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return buffer.getvalue()


def _report(kb, main, subset_scores, settings, setup, seed, motion_stride, subset_stride, score_every, seconds,
            n_paths) -> list[str]:
    overall = aggregate(main, "5 units")
    get = lambda m: overall.get(("overall", m), (float("nan"),) * 5)  # noqa: E731
    rec, oracle, mean = get("reconstruction")[0], get("oracle")[0], get("mean pose")[0]
    lines = ["# Reconstruction from five units: HDM05 leave one actor out", "",
             f"- motions: {len(range(0, n_paths, motion_stride))} of {n_paths} HDM05 cut motions "
             f"(every {motion_stride}), each actor held out in turn against the other four actors' knowledge base",
             f"- input: {setup.describe()}, seed {seed}",
             f"- settings: {settings.describe()}",
             f"- scored every {score_every}th frame (all frames run through the causal filter; jitter on all "
             "frames); poses on the held-out actor's own skeleton, root position and heading aligned",
             f"- {seconds:.0f} s for the main table", "",
             f"**Overall: reconstruction {rec:.2f} cm; oracle {oracle:.2f} cm (ratio {rec / oracle:.2f}, target "
             f"<= 1.5); database mean pose {mean:.2f} cm (ratio {rec / mean:.2f}, target <= 0.5).**", "",
             "| class | frames | " + " | ".join(f"{m} cm" for m in METHODS) + " | reconstruction deg | "
             "nearest deg | oracle deg | jitter rec. | jitter truth | drift cm/10 s |",
             "|---" * (len(METHODS) + 8) + "|"]
    per_class = aggregate(main, "5 units", key=lambda s: s.label)
    for label in sorted({s.label for s in main}) + ["overall"]:
        table = overall if label == "overall" else per_class
        row = {m: table.get((label, m)) for m in METHODS + ("truth", "drift")}
        if row["reconstruction"] is None:
            continue
        cells = [f"{row[m][0]:.2f}" if row[m] else "" for m in METHODS]
        lines.append(f"| {label} | {row['reconstruction'][4]} | " + " | ".join(cells)
                     + f" | {row['reconstruction'][1]:.1f} | {row['nearest'][1]:.1f} | {row['oracle'][1]:.1f} | "
                     f"{row['reconstruction'][2]:.0f} | {row['truth'][2]:.0f} | "
                     + (f"{row['drift'][0]:.1f} |" if row["drift"] else " |"))
    lines += ["", f"Compute per frame (search, OLNG, blend, refinement): {get('reconstruction')[3]:.2f} ms mean.",
              "Jitter: mean |d³p/dt³| of the joints in m/s³.  Drift: the root's horizontal travel from the "
              "first frame to the last against the truth's, not aligned, per 10 s of take (frame-weighted)."]
    if subset_scores:
        lines += ["", f"## Sensor subsets (every {subset_stride}th motion)", "",
                  "| units | reconstruction cm | nearest cm | reconstruction deg | oracle cm | mean pose cm |",
                  "|---|---|---|---|---|---|"]
        for config in dict.fromkeys(s.config for s in subset_scores if s.config != "baseline"):
            a = aggregate(subset_scores, config)
            r, n, o, mp = (a.get(("overall", m)) for m in ("reconstruction", "nearest", "oracle", "mean pose"))
            lines.append(f"| {config} | {r[0]:.2f} | {n[0]:.2f} | {r[1]:.1f} | {o[0]:.2f} | {mp[0]:.2f} |")
    return lines
