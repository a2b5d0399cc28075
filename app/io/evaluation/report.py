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
    """Header and rows of the per-class averaged maximum F-measure (classes with queries, then the average)."""
    sets = [fs for fs in FEATURE_SETS if fs in evaluations]
    first = evaluations[sets[0]]
    header = ["class"] + [SET_TITLES[fs] for fs in sets]
    if paper:
        header += [f"paper {SET_TITLES[fs]}" for fs in sets]
    rows = []
    for k, label in enumerate(first.query_classes_present):
        row = [str(label)] + [float(evaluations[fs].class_max_f[k]) for fs in sets]
        if paper:
            row += [paper(str(label), fs) for fs in sets]
        rows.append(row)
    average = ["average"] + [evaluations[fs].mean_max_f for fs in sets] + ([None] * len(sets) if paper else [])
    return header, rows + [average]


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
    written.append(_csv(out / "max_f.csv", header, [[r[0]] + [_fmt(v) for v in r[1:]] for r in rows]))
    return written


def markdown(evaluations: dict[str, Evaluation], setup: list[str], paper=None, abbreviations=None) -> str:
    """The evaluation as Markdown: setup, per-class max F table, true-match distributions, confusion."""
    lines = ["# Cross-modal retrieval evaluation", ""] + [f"- {line}" for line in setup] + [""]
    header, rows = class_table(evaluations, paper)
    lines += ["## Averaged maximum F-measure per query class", "",
              "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        name = row[0] if not abbreviations or row[0] not in abbreviations else f"{row[0]} ({abbreviations[row[0]]})"
        lines.append("| " + " | ".join([name] + [_fmt(v) or "–" for v in row[1:]]) + " |")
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
