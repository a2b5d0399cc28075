"""Why v_ĝ trails v_a under the paper's protocol on HDM05, one hypothesis per row.

``python -m app.experiments.hdm05.paper_gap --data DIR [--database-actors …] [--query-actors …]``
prints one Markdown table: the averaged maximum F-measure of v_a, v_â and v_ĝ
under the paper's protocol (30 Hz, plain DTW, accumulated cost, raw units, no
feedback) and under one change at a time:

* **clean queries** -- the query actors' virtual sensors (no simulated MTx at
  all), and simulated MTx without the mounting error (data-sheet noise only):
  is it the sensors?
* **equal class sizes** -- every class subsampled to the smallest (mean of
  five seeded draws): is it the class mix?
* **standardisation** -- per-dimension z-scores fitted on the documents;
* **length-normalised cost** -- ``n_plus_m`` (accumulated cost / (n + m));
* **pitch only** -- v_ĝ with every roll column held at 0: roll φ is ill-defined
  where a sensor's axis points near the vertical (the database's sensor
  placement decides how often), so this asks whether roll carries the loss;

then :func:`length_bias`: how long the ten nearest documents are and how many
belong to the two large classes of short cuts, per set and cost.

Run it on the default split (already looked at), so no new split is spent on a
diagnosis.  Research code: queries and documents come from the cached cut
motions (:class:`~app.experiments.hdm05.motions.CutMotions`).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.hdm05 import DATABASE_ACTORS, QUERY_ACTORS
from app.core.retrieval.settings import SET_TITLES, BaseFeatures
from app.core.retrieval.simulation import QuerySimulation
from app.core.retrieval.validation import Motions, equal_size_evaluation, held_out_evaluation, held_out_matrices
from app.experiments.hdm05.motions import CutMotions
from app.experiments.hdm05.protocol import classical_settings


def _pitch_only(bases: list) -> list:
    """The same features with v_ĝ's roll columns (every second one) set to 0."""
    out = []
    for b in bases:
        ghat = b.sets["ghat"].copy()
        ghat[:, 1::2] = 0.0
        out.append(BaseFeatures(b.rate, {**b.sets, "ghat": ghat}, b.order))
    return out


def rows(motions: CutMotions, database_actors, query_actors, seed: int = 0) -> list[tuple[str, dict, dict | None]]:
    """(change, feature set -> mean max F, feature set -> per-class max F or None) per hypothesis."""
    db = np.flatnonzero(np.isin(motions.actors, list(database_actors)))
    qs = np.flatnonzero(np.isin(motions.actors, list(query_actors)))
    docs = motions.documents(db)
    database = Motions(motions.labels[db], motions.actors[db], docs, [])

    def queries(bases):
        return Motions(motions.labels[qs], motions.actors[qs], [], bases)

    benchmark = queries(motions.queries(qs, QuerySimulation(angle_deg=5.0, offset_m=0.02), seed))
    no_mounting = queries(motions.queries(qs, QuerySimulation(angle_deg=0.0, offset_m=0.0), seed))
    clean = queries(motions.documents(qs))
    paper = {fs: classical_settings(fs) for fs in FEATURE_SETS}
    out = []

    def run(name, change=lambda s: s, data=database, query=benchmark, per_class=False):
        results = {fs: held_out_evaluation(change(s), data, query) for fs, s in paper.items()}
        out.append((name, {fs: r.mean_max_f for fs, r in results.items()},
                    {fs: r.class_max_f for fs, r in results.items()} if per_class else None))
        return results

    base = run("paper's protocol (simulated MTx, 5° / 2 cm)", per_class=True)
    run("clean queries: the query actors' virtual sensors", query=clean, per_class=True)
    run("simulated MTx without mounting error (noise only)", query=no_mounting)
    equal = {fs: equal_size_evaluation(s, database, benchmark, 5, seed) for fs, s in paper.items()}
    out.append((f"equal class sizes (T = {equal['a'].size}, 5 draws)",
                {fs: r.mean_max_f for fs, r in equal.items()}, {fs: r.class_max_f for fs, r in equal.items()}))
    run("standardised (z-scores fitted on the documents)", lambda s: replace(s, standardise=True))
    run("length-normalised cost n_plus_m", lambda s: replace(s, normalization="n_plus_m"), per_class=True)
    run("n_plus_m and standardised", lambda s: replace(s, normalization="n_plus_m", standardise=True))
    pitch_db = Motions(database.labels, database.actors, _pitch_only(docs), [])
    run("v_ĝ pitch only (roll columns 0)", data=pitch_db, query=queries(_pitch_only(benchmark.queries)))
    run("clean queries and n_plus_m", lambda s: replace(s, normalization="n_plus_m"), query=clean)
    out.append(("chance (random ranking)", {fs: base[fs].mean_chance for fs in FEATURE_SETS}, None))
    classes = base["a"].query_classes_present
    return out, classes, base["a"]


def markdown(out, classes, base) -> str:
    lines = ["| change from the paper's protocol | " + " | ".join(SET_TITLES[fs] for fs in FEATURE_SETS)
             + " | v_ĝ − v_a |", "|---|---|---|---|---|"]
    for name, means, _ in out:
        lines.append(f"| {name} | " + " | ".join(f"{means[fs]:.3f}" for fs in FEATURE_SETS)
                     + f" | {means['ghat'] - means['a']:+.3f} |")
    detailed = [(n, pc) for n, _, pc in out if pc is not None]
    lines += ["", "| class | T | chance | " + " | ".join(f"{n}: v_a / v_ĝ" for n, _ in detailed) + " |",
              "|---|---|---|" + "---|" * len(detailed)]
    for k, label in enumerate(classes):
        lines.append(f"| {label} | {base.class_sizes[k]} | {base.chance[k]:.2f} | "
                     + " | ".join(f"{pc['a'][k]:.2f} / {pc['ghat'][k]:.2f}" for _, pc in detailed) + " |")
    return "\n".join(lines)


SHORT_CLASSES = ("hopBothLegs1hops", "squat1Reps")
"""The two large classes of short cuts (median 0.75 s and 1.44 s, against 1.61 s over all documents)."""


def length_bias(motions: CutMotions, database_actors, query_actors, seed: int = 0) -> list[str]:
    """Markdown: how long the ten nearest documents are, and how many are of the short large classes
    among the other classes' queries, under the accumulated and the ``n_plus_m`` cost."""
    db = np.flatnonzero(np.isin(motions.actors, list(database_actors)))
    qs = np.flatnonzero(np.isin(motions.actors, list(query_actors)))
    docs = motions.documents(db)
    database = Motions(motions.labels[db], motions.actors[db], docs, [])
    queries = Motions(motions.labels[qs], motions.actors[qs], [],
                      motions.queries(qs, QuerySimulation(angle_deg=5.0, offset_m=0.02), seed))
    seconds = np.array([len(d.sets["a"]) / d.rate for d in docs])
    others = ~np.isin(queries.labels, SHORT_CLASSES)
    lines = ["", f"| set, cost | mean length of the 10 nearest (s) | share of {' + '.join(SHORT_CLASSES)} among the "
                 "10 nearest, queries of the other classes |", "|---|---|---|"]
    for fs in ("a", "ghat"):
        for norm in ("none", "n_plus_m"):
            matrix, _ = held_out_matrices(replace(classical_settings(fs), normalization=norm), database, queries)
            top = np.argsort(matrix, axis=1, kind="stable")[:, :10]
            short = np.isin(database.labels[top], SHORT_CLASSES)
            lines.append(f"| {SET_TITLES[fs]}, {norm} | {seconds[top].mean():.2f} | {short[others].mean():.2f} |")
    return lines + ["", f"(all documents: median {np.median(seconds):.2f} s; the two classes are "
                        f"{int(np.isin(database.labels, SHORT_CLASSES).sum())} of {len(docs)} documents)"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="the HDM05 folder (with cut_amc/)")
    parser.add_argument("--database-actors", nargs="+", default=list(DATABASE_ACTORS))
    parser.add_argument("--query-actors", nargs="+", default=list(QUERY_ACTORS))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    from app.paths import cache_dir

    motions = CutMotions(args.data, cache_dir() / "hdm05-protocol")
    print(markdown(*rows(motions, args.database_actors, args.query_actors, args.seed)))
    print("\n".join(length_bias(motions, args.database_actors, args.query_actors, args.seed)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
