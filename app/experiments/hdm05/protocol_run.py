"""``xmodal evaluate --benchmark hdm05``: the validated protocol end to end, files written.

Runs :func:`app.experiments.hdm05.protocol.run_protocol`, then with the settings it chose (and
the classical ones) the sensor-subset test, the degradation study and the real
Neura walk as a query; writes ``protocol.md``, ``degradation.png``, CSV tables
and, per single feature set, the Fig. 4 files of the chosen and of the
classical setting (``chosen/``, ``classical/``).
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.hdm05 import abbreviations, paper_value
from app.core.retrieval.settings import SET_TITLES, raw_sequence
from app.core.retrieval.validation import Motions, held_out_evaluation, query_distances
from app.experiments.hdm05.degradation_figure import write_degradation_figure
from app.experiments.hdm05.motions import CutMotions
from app.experiments.hdm05.protocol import ProtocolResult, classical_settings, degradation, run_protocol
from app.experiments.hdm05.protocol_report import protocol_markdown, write_protocol_tables
from app.experiments.library_evaluation import QuerySet, write_evaluation
from app.experiments.neura_walk import WALK_SENSORS, walk_query, walk_residuals

LEVELS = (0.0, 1.0, 2.0)
WINDOW_S = 2.0  # about four walking steps, the length of the HDM05 jogging and sneaking cuts


def _fixed_settings(result: ProtocolResult) -> dict:
    """The settings the follow-up studies use: chosen per single set, the best overall, classical v_a and v_ĝ.

    Identical settings appear once, under all their names (``chosen v_a = classical v_a``).
    """
    sensors = result.chosen["best"].settings.sensors
    named = [(f"chosen {SET_TITLES[fs]}", result.chosen[SET_TITLES[fs]].settings) for fs in FEATURE_SETS]
    named += [(f"best ({result.chosen['best'].settings.name})", result.chosen["best"].settings),
              ("classical v_a", classical_settings("a", sensors)), ("classical v_ĝ", classical_settings("ghat", sensors))]
    merged: dict = {}
    for name, settings in named:
        merged.setdefault(settings, []).append(name)
    return {" = ".join(names): settings for settings, names in merged.items()}


def _subset_lines(result, motions, database_actors, query_actors) -> list[str]:
    db_idx = np.flatnonzero(np.isin(motions.actors, list(database_actors)))
    q_idx = np.flatnonzero(np.isin(motions.actors, list(query_actors)))
    database = Motions(motions.labels[db_idx], motions.actors[db_idx], motions.documents(db_idx), [])
    queries = Motions(motions.labels[q_idx], motions.actors[q_idx], [],
                      motions.queries(q_idx, result.setup, result.seed))
    lines = [f"## Queries and library restricted to {', '.join(WALK_SENSORS)} (the sensors the Neura walk has)", "",
             "The settings chosen with all five sensors, evaluated once with three on both sides.", "",
             "| settings | five sensors | three sensors |", "|---|---|---|"]
    for name, s in _fixed_settings(result).items():
        full = held_out_evaluation(s, database, queries).mean_max_f
        sub = held_out_evaluation(replace(s, sensors=WALK_SENSORS), database, queries).mean_max_f
        lines.append(f"| {name} ({s.describe()}) | {full:.3f} | {sub:.3f} |")
    return lines + [""]


def _neura_lines(result, motions, database_actors, walk, k: int = 10, window_s: float = WINDOW_S) -> list[str]:
    query, angles = walk_query(walk)
    db_idx = np.flatnonzero(np.isin(motions.actors, list(database_actors)))
    docs, labels = motions.documents(db_idx), motions.labels[db_idx]
    codes = abbreviations(sorted(set(labels.tolist())))
    lines = [f"## The real Neura Sparse walk (Xsens MTw: {', '.join(WALK_SENSORS)}) as a query", "",
             f"`{walk}`; the units levelled into the HDM05 sensor frames from their mean gravity direction "
             f"(turned by {', '.join(f'{n} {a:.0f}°' for n, a in angles.items())}); the rotation about the "
             f"vertical of each unit stays unknown, so roll φ is only approximate. Library: the database actors' "
             f"documents restricted to the same three sensors. HDM05 has no plain walking class; the nearest are "
             f"jogging (JL) and sneaking (S2). The whole take is one long query against short documents; the last "
             f"column ranks consecutive {window_s:g} s windows of it instead (each window's nearest document).", "",
             f"| settings | the {k} nearest documents to the whole take | nearest class of each {window_s:g} s window |",
             "|---|---|---|"]
    for name, s in _fixed_settings(result).items():
        s = replace(s, sensors=WALK_SENSORS)
        raw = raw_sequence(query, s)
        order = np.argsort(query_distances(s, docs, raw), kind="stable")[:k]
        step = int(round(window_s * s.rate))
        tally: dict = {}
        for start in range(0, len(raw) - step + 1, step):
            nearest = labels[int(np.argmin(query_distances(s, docs, raw[start:start + step])))]
            tally[codes[nearest]] = tally.get(codes[nearest], 0) + 1
        windows = ", ".join(f"{c} {n}" for c, n in sorted(tally.items(), key=lambda x: -x[1]))
        lines.append(f"| {name} | " + " ".join(codes[labels[i]] for i in order) + f" | {windows} |")
    legend = ", ".join(f"{c} = {n}" for n, c in codes.items())
    return lines + ["", f"Codes: {legend}.", ""]


def run_benchmark(data, cache, out, *, database_actors, query_actors, setup, seed=0, grid=None,
                  sensors=tuple(PAPER_SENSORS), walk=None, run_degradation=True, progress=None) -> tuple[ProtocolResult, list[Path]]:
    """Everything ``xmodal evaluate --benchmark hdm05`` does; returns the result and the files written."""
    out = Path(out)
    motions = CutMotions(data, cache)
    result = run_protocol(motions, database_actors, query_actors, setup=setup, seed=seed, grid=grid,
                          sensors=sensors, progress=progress)
    extra = _subset_lines(result, motions, database_actors, query_actors)
    written = write_protocol_tables(out, result)
    if walk is not None:
        extra += _neura_lines(result, motions, database_actors, walk)
    degradation_lines = []
    if run_degradation:
        residuals = walk_residuals(walk) if walk is not None else ()
        curves = degradation(motions, database_actors, query_actors, _fixed_settings(result), residuals=residuals,
                             levels=LEVELS, seed=seed, progress=progress)
        written.append(write_degradation_figure(out / "degradation.png", curves, LEVELS,
                                                "averaged max F on the query actors as the sensor errors grow"))
        degradation_lines = _degradation_lines(curves, residuals)
        with open(out / "degradation.csv", "w", encoding="utf-8", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["error", "settings"] + [f"level {v:g}" for v in LEVELS])
            for kind, rows in curves.items():
                writer.writerows([kind, name] + [f"{v:.4f}" for v in values] for name, values in rows.items())
        written.append(out / "degradation.csv")
    (out / "protocol.md").write_text(protocol_markdown(result, extra, degradation_lines), encoding="utf-8")
    written.append(out / "protocol.md")
    q_idx = np.flatnonzero(np.isin(motions.actors, list(query_actors)))
    names = QuerySet(names=[str(motions.paths[i]) for i in q_idx], labels=list(motions.labels[q_idx]))
    chosen = {fs: result.test[SET_TITLES[fs]] for fs in FEATURE_SETS}
    written += write_evaluation(out / "chosen", chosen, names, [f"{SET_TITLES[fs]}: "
                                + result.chosen[SET_TITLES[fs]].settings.describe() for fs in FEATURE_SETS],
                                paper_value, title="settings chosen by leave-one-actor-out validation")
    written += write_evaluation(out / "classical", result.classical, names, ["the paper's classical setting"],
                                paper_value, title="classical setting")
    return result, written


def _degradation_lines(curves: dict, residuals) -> list[str]:
    lines = ["## Degradation: averaged maximum F on the query actors as the sensor errors grow", "",
             "Settings fixed beforehand (chosen by validation at the benchmark's error level, or classical); "
             "level 0 = the MTx data-sheet noise alone, 1 = the stated realistic level of each kind, 2 = twice "
             "that. Plot: `degradation.png`.", ""]
    if residuals:
        lines += ["Measured residuals (real MTw vs virtual sensors from Vicon, Neura walk, after time offset, "
                  "mounting and heading are removed): " + ", ".join(
                      f"{n} {r.rms_deg:.1f}° RMS and {r.acc_rms:.2f} m/s² RMS" for n, r in residuals)
                  + "; the forearms replay the shanks'.", ""]
    names = list(next(iter(curves.values())))
    lines += ["| error | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for kind, rows in curves.items():
        lines.append(f"| {kind} | " + " | ".join(" → ".join(f"{v:.2f}" for v in rows[n]) for n in names) + " |")
    return lines + [""]
