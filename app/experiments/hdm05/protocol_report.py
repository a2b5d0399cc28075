"""The protocol's report: chosen settings, validation scores, test results beside the classical ones.

:func:`protocol_markdown` writes ``protocol.md``; :func:`write_protocol_tables`
the CSV files behind it (``validation.csv``: every grid setting with its
per-fold scores; ``chosen.csv``; ``degradation.csv``).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.settings import SET_TITLES
from app.experiments.hdm05.protocol import ProtocolResult


def _f(value) -> str:
    return "–" if value is None or (isinstance(value, float) and np.isnan(value)) else f"{value:.3f}"


def grid_statement(candidates) -> str:
    """The grid that was searched, axis by axis, in one sentence (stated in every report)."""
    settings = [c.settings for c in candidates]

    def values(attr, fmt):
        def get(s):
            return (s.feedback, s.feedback_weight) if attr == "feedback_pair" else getattr(s, attr)
        return ", ".join(fmt(v) for v in dict.fromkeys(get(s) for s in settings))
    names = ", ".join(dict.fromkeys(s.name for s in settings))
    return (f"{len(settings)} settings: feature sets {{{names}}} (stacked sets always standardised) × rate "
            f"{{{values('rate', lambda r: f'{r:g}')}}} Hz × per-dimension standardisation "
            f"{{{values('standardise', lambda b: 'on' if b else 'off')}}} × derivative τ "
            f"{{{values('derivative', lambda d: f'{d:g}')}}} s × Sakoe-Chiba band "
            f"{{{values('band_s', lambda b: 'none' if b is None else f'{b:g} s')}}} × normalization "
            f"{{{values('normalization', str)}}} × pseudo-relevance feedback (m nearest, weight) "
            f"{{{values('feedback_pair', lambda f: 'off' if not f[0] else f'{f[0]}, {f[1]:g}')}}}; step pattern "
            f"(1,0), (0,1), (1,1) with unit weights throughout")


def _chosen_rows(result: ProtocolResult):
    for name, c in result.chosen.items():
        if name == "best":
            continue
        single = c.settings.sets[0] if len(c.settings.sets) == 1 else None
        yield (name, c, result.test[name], result.classical.get(single) if single else None,
               result.balanced_test.get(name), result.balanced_classical.get(single) if single else None,
               result.equal_test.get(name), result.equal_classical.get(single) if single else None)


def protocol_markdown(result: ProtocolResult, extra: list[str] = (), degradation_lines: list[str] = ()) -> str:
    """The report as Markdown."""
    best = result.chosen["best"]
    folds = ", ".join(f"held-out {a}" for a in sorted(result.database_actors))
    lines = ["# HDM05 benchmark: settings chosen by leave-one-actor-out on the database actors", "",
             f"- database actors {' '.join(result.database_actors)} ({result.n_documents} documents, virtual "
             f"sensors from the skeleton); query actors {' '.join(result.query_actors)} ({result.n_queries} queries)",
             f"- queries: {result.setup.describe()}, seed {result.seed}",
             f"- validation: for each database actor, its simulated queries against the other database actors' "
             f"documents ({folds}); score = averaged maximum F-measure over the classes, mean over the folds; "
             f"standardisation fitted on that fold's documents only; no query actor is used for any choice",
             f"- grid: {grid_statement(result.candidates)}",
             f"- **chosen overall: {best.settings.describe()}** (validation {best.score:.3f})", ""]
    lines += ["## Chosen per feature-set option, then tested once on the query actors", "",
              "| option | chosen settings | validation (per fold) | validation | test | classical test (paper's protocol) "
              "| balanced test | balanced paper's | equal sizes test | equal sizes paper's |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, c, test, classical, bal, bal_classical, equal, equal_classical in _chosen_rows(result):
        lines.append(f"| {name}{' **(best)**' if c is best else ''} | {c.settings.describe()} | "
                     f"{' / '.join(f'{s:.3f}' for s in c.fold_scores)} | {c.score:.3f} | {test.mean_max_f:.3f} | "
                     f"{_f(classical.mean_max_f if classical else None)} | {_f(bal.mean_max_f if bal else None)} | "
                     f"{_f(bal_classical.mean_max_f if bal_classical else None)} | "
                     f"{_f(equal.mean_max_f if equal else None)} | "
                     f"{_f(equal_classical.mean_max_f if equal_classical else None)} |")
    lines += ["", "Paper's protocol (the classical setting): 30 Hz, raw units, no derivative, accumulated cost, no band, "
                  "no feedback. Chance level of the average over classes (random ranking): "
                  f"{_f(result.test['best'].mean_chance)}.", ""]
    lines += _per_class(result)
    short = ", ".join(f"{k} ({v})" for k, v in sorted(result.short_classes.items())) or "none"
    lines += ["", f"**Balanced variant:** at most 10 documents per class drawn round-robin over the database actors "
                  f"({result.n_balanced} documents); classes with fewer than 10 (flagged): {short}.", ""]
    lines += list(extra)
    lines += _top_candidates(result)
    lines += list(degradation_lines)
    return "\n".join(lines) + "\n"


def _per_class(result: ProtocolResult) -> list[str]:
    """Per query class: T, the chance level, the paper's protocol beside the validated settings (full database),
    then the same with equal class sizes."""
    names = [n for n in result.chosen if n != "best"]
    singles = [fs for fs in FEATURE_SETS if SET_TITLES[fs] in names]
    stacked = [n for n in names if n not in SET_TITLES.values()]
    first = result.test[names[0]]
    header = (["T", "chance"] + [f"paper {SET_TITLES[fs]}" for fs in FEATURE_SETS]
              + [f"validated {SET_TITLES[fs]}" for fs in singles] + [f"validated {n}" for n in stacked])
    keys = [SET_TITLES[fs] for fs in singles] + stacked
    lines = ["## Averaged maximum F-measure per query class: the paper's protocol beside the validated settings", "",
             f"Full database ({result.n_documents} documents). T = the class's documents; chance = the expected "
             "maximum F of a random ranking with T relevant of all documents (exact, `app/core/retrieval/chance.py`). "
             "Paper's protocol: 30 Hz, plain DTW, accumulated cost, raw units, no derivative, no band, no "
             "pseudo-relevance feedback.", "",
             "| class | " + " | ".join(header) + " |", "|---|" + "---|" * len(header)]
    for k, label in enumerate(first.query_classes_present):
        cells = ([result.classical[fs].class_max_f[k] for fs in FEATURE_SETS]
                 + [result.test[n].class_max_f[k] for n in keys])
        lines.append(f"| {label} | {first.class_sizes[k]} | {first.chance[k]:.2f} | "
                     + " | ".join(f"{v:.2f}" for v in cells) + " |")
    cells = [result.classical[fs].mean_max_f for fs in FEATURE_SETS] + [result.test[n].mean_max_f for n in keys]
    lines.append(f"| **average** | {int(first.class_sizes.sum())} | **{first.mean_chance:.3f}** | "
                 + " | ".join(f"**{v:.3f}**" for v in cells) + " |")
    if result.equal_test:
        lines += _equal_per_class(result, keys)
    return lines


def _equal_per_class(result: ProtocolResult, keys) -> list[str]:
    eq = next(iter(result.equal_classical.values()))
    header = [f"paper {SET_TITLES[fs]}" for fs in FEATURE_SETS] + [f"validated {n}" for n in keys]
    lines = ["", f"### Balanced: every class subsampled to T = {eq.size} documents ({eq.documents} in all), mean of "
                 f"{eq.draws} draws (seeds [{result.seed}, 0..{eq.draws - 1}]); chance {eq.chance:.3f} for every "
                 "class", "",
             "| class | " + " | ".join(header) + " |", "|---|" + "---|" * len(header)]
    rows = [result.equal_classical[fs] for fs in FEATURE_SETS] + [result.equal_test[n] for n in keys]
    for k, label in enumerate(eq.classes):
        lines.append(f"| {label} | " + " | ".join(f"{r.class_max_f[k]:.2f}" for r in rows) + " |")
    lines.append("| **average** | " + " | ".join(f"**{r.mean_max_f:.3f}** ± {r.spread:.3f}" for r in rows) + " |")
    return lines


def _top_candidates(result: ProtocolResult, n: int = 12) -> list[str]:
    ranked = sorted(result.candidates, key=lambda c: -c.score)[:n]
    lines = [f"## The {n} best settings by validation score (database actors only)", "",
             "| validation | per fold | settings |", "|---|---|---|"]
    lines += [f"| {c.score:.3f} | {' / '.join(f'{s:.3f}' for s in c.fold_scores)} | {c.settings.describe()} |"
              for c in ranked]
    return lines + [""]


def write_protocol_tables(out: str | Path, result: ProtocolResult) -> list[Path]:
    """``validation.csv`` (every setting) and ``chosen.csv``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    actors = sorted(result.database_actors)
    with open(out / "validation.csv", "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["settings", "sets", "rate", "standardise", "derivative_s", "normalization", "band_s",
                         "feedback_documents", "feedback_weight", "validation"] + [f"held_out_{a}" for a in actors])
        for c in result.candidates:
            s = c.settings
            writer.writerow([s.name, "+".join(s.sets), s.rate, s.standardise, s.derivative, s.normalization,
                             "" if s.band_s is None else s.band_s, s.feedback, s.feedback_weight, f"{c.score:.4f}"]
                            + [f"{v:.4f}" for v in c.fold_scores])
    with open(out / "chosen.csv", "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["option", "settings", "validation", "test", "balanced test"])
        for name, c in result.chosen.items():
            writer.writerow([name, c.settings.describe(), f"{c.score:.4f}", f"{result.test[name].mean_max_f:.4f}",
                             f"{result.balanced_test[name].mean_max_f:.4f}" if name in result.balanced_test else ""])
    return [out / "validation.csv", out / "chosen.csv"]
