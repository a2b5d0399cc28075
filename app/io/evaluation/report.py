"""Writing an evaluation: CSV tables, a Markdown summary (the figure is in :mod:`.figure`).

Files in the output folder, per feature set ``S``:

* ``confusion_S.csv`` -- rows query class, columns document class, fraction of
  the ten best-ranked documents (Fig. 4 b, left);
* ``true_matches_S.csv`` -- queries with t = 0..10 true matches (Fig. 4 b, right);
* ``queries_S.csv`` -- per query: file, class, true matches, maximum F-measure;

and for all sets ``max_f.csv`` (class x set, averaged maximum F-measure and the
paper's value where it has one, Fig. 4 c) and ``evaluation.md``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.evaluation import Evaluation
from app.io.atomic import atomic_write

SET_TITLES = {"a": "v_a", "ahat": "v_â", "ghat": "v_ĝ"}


def _csv(path: Path, header, rows) -> Path:
    with atomic_write(path, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _fmt(value) -> str:
    return "" if value is None or (isinstance(value, float) and np.isnan(value)) else f"{value:.2f}"


def class_table(evaluations: dict, paper=None) -> tuple[list[str], list[list]]:
    """Header and rows of the per-class averaged maximum F-measure (classes with queries, then the average).

    Columns: class, T (the class's documents), chance (the expected max F of a random ranking with T of
    all documents), one per feature set, and the paper's published values if ``paper`` is given.
    """
    sets = [fs for fs in FEATURE_SETS if fs in evaluations]
    first = evaluations[sets[0]]
    header = ["class", "T", "chance"] + [SET_TITLES[fs] for fs in sets]
    if paper:
        header += [f"paper {SET_TITLES[fs]}" for fs in sets]
    rows = []
    for k, label in enumerate(first.query_classes_present):
        row = [str(label), int(first.class_sizes[k]), float(first.chance[k])]
        row += [float(evaluations[fs].class_max_f[k]) for fs in sets]
        if paper:
            row += [paper(str(label), fs) for fs in sets]
        rows.append(row)
    average = (["average", int(first.class_sizes.sum()), first.mean_chance] + [evaluations[fs].mean_max_f for fs in sets]
               + ([None] * len(sets) if paper else []))
    return header, rows + [average]


def protocols_lines(protocols: dict, equal: dict | None = None) -> list[str]:
    """Markdown: per class T, chance and each protocol's max F per feature set side by side
    (``protocols``: name -> feature set -> Evaluation), then the same with equal class sizes
    (``equal``: name -> feature set -> EqualSizeResult)."""
    names = list(protocols)
    first_sets = protocols[names[0]]
    sets = [fs for fs in FEATURE_SETS if fs in first_sets]
    first = first_sets[sets[0]]
    header = ["class", "T", "chance"] + [f"{n} {SET_TITLES[fs]}" for n in names for fs in sets]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for k, label in enumerate(first.query_classes_present):
        cells = [f"{protocols[n][fs].class_max_f[k]:.2f}" for n in names for fs in sets]
        lines.append(f"| {label} | {first.class_sizes[k]} | {first.chance[k]:.2f} | " + " | ".join(cells) + " |")
    cells = [f"**{protocols[n][fs].mean_max_f:.3f}**" for n in names for fs in sets]
    lines.append(f"| **average** | {int(first.class_sizes.sum())} | {first.mean_chance:.3f} | " + " | ".join(cells)
                 + " |")
    if equal:
        eq = next(iter(equal[names[0]].values()))
        lines += ["", f"Equal class sizes: every class subsampled to T = {eq.size} documents ({eq.documents} in all), "
                      f"mean of {eq.draws} seeded draws; chance {eq.chance:.3f} for every class.", "",
                  "| class | " + " | ".join(header[3:]) + " |", "|---|" + "---|" * (len(header) - 3)]
        for k, label in enumerate(eq.classes):
            lines.append(f"| {label} | " + " | ".join(f"{equal[n][fs].class_max_f[k]:.2f}" for n in names
                                                      for fs in sets) + " |")
        lines.append("| **average** | " + " | ".join(f"**{equal[n][fs].mean_max_f:.3f}** ± {equal[n][fs].spread:.3f}"
                                                     for n in names for fs in sets) + " |")
    return lines


def write_tables(out: str | Path, evaluations: dict[str, Evaluation], query_names, query_classes,
                 paper=None) -> list[Path]:
    """Write the CSV files; ``paper(class, set) -> float | None`` adds the published values."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for fs, result in evaluations.items():
        labels = [str(c) for c in result.classes]
        n_query_classes = len(result.query_classes_present)
        written.append(_csv(out / f"confusion_{fs}.csv", ["query class \\ document class"] + labels,
                            [[labels[r]] + [f"{v:.4f}" for v in result.confusion[r]]
                             for r in range(n_query_classes)]))
        written.append(_csv(out / f"true_matches_{fs}.csv", ["true matches in top %d" % result.top, "queries"],
                            list(enumerate(result.true_match_distribution.tolist()))))
        written.append(_csv(out / f"queries_{fs}.csv", ["query", "class", "true matches", "max F"],
                            [[name, label, int(t), f"{f:.4f}"] for name, label, t, f in
                             zip(query_names, query_classes, result.true_matches, result.max_f)]))
    header, rows = class_table(evaluations, paper)
    written.append(_csv(out / "max_f.csv", header, [[r[0], str(r[1])] + [_fmt(v) for v in r[2:]] for r in rows]))
    return written


def markdown(evaluations: dict[str, Evaluation], setup: list[str], paper=None, abbreviations=None,
             protocols: dict | None = None, equal: dict | None = None) -> str:
    """The evaluation as Markdown: setup, per-class max F table (with T and the chance level), the protocols
    side by side if given (:func:`protocols_lines`), true-match distributions, confusion."""
    lines = ["# Cross-modal retrieval evaluation", ""] + [f"- {line}" for line in setup] + [""]
    header, rows = class_table(evaluations, paper)
    lines += ["## Averaged maximum F-measure per query class", "",
              "T = the class's documents in the library; chance = the expected maximum F of a random ranking "
              "with T relevant of all documents (exact; `app/core/retrieval/chance.py`).", "",
              "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        name = row[0] if not abbreviations or row[0] not in abbreviations else f"{row[0]} ({abbreviations[row[0]]})"
        lines.append("| " + " | ".join([name, str(row[1])] + [_fmt(v) or "–" for v in row[2:]]) + " |")
    if protocols:
        lines += ["", "## The settings given beside the paper's protocol (plain DTW, accumulated cost, raw "
                      "units, no band, no feedback)", ""] + protocols_lines(protocols, equal)
    first = next(iter(evaluations.values()))
    lines += ["", f"## True matches among the {first.top} best-ranked documents", "",
              "| set | " + " | ".join(str(t) for t in range(first.top + 1)) + " |",
              "|---|" + "---|" * (first.top + 1)]
    for fs, result in evaluations.items():
        lines.append(f"| {SET_TITLES[fs]} | " + " | ".join(str(v) for v in result.true_match_distribution) + " |")
    for fs, result in evaluations.items():
        codes = [abbreviations.get(str(c), str(c)) if abbreviations else str(c) for c in result.classes]
        lines += ["", f"## Confusion among the top {result.top}, {SET_TITLES[fs]} (% of the documents; rows: query "
                      "class)", "", "| | " + " | ".join(codes) + " |", "|---|" + "---|" * len(codes)]
        for r in range(len(result.query_classes_present)):
            lines.append(f"| {codes[r]} | " + " | ".join(f"{100 * v:.0f}" if v else "·" for v in result.confusion[r])
                         + " |")
    return "\n".join(lines) + "\n"
