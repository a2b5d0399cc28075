"""The evaluation as one PNG laid out like the paper's Fig. 4 (matplotlib, Agg backend).

(a) the motion classes and their codes; (b) per feature set the confusion
matrix of the ten best-ranked documents (dark = large share; rows: query class)
and the true-match distribution beside it; (c) the averaged maximum F-measure
per feature set and class, the average over the classes in the last column, and the chance
level of each class (the expected maximum F of a random ranking with the class's T of N documents).

matplotlib (Agg canvas, no pyplot) is imported here only, so nothing else of xmodal needs it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.io.atomic import atomic_write


_MATH_TITLES = {"a": r"$v_a$", "ahat": r"$v_{\hat{a}}$", "ghat": r"$v_{\hat{g}}$"}


def _class_list(ax, classes, codes) -> None:
    ax.axis("off")
    ax.set_title("(a) motion classes", loc="left", fontsize=11)
    text = "\n".join(f"{codes[c]:>4}  {c}" for c in classes)
    ax.text(0.0, 1.0, text, va="top", ha="left", family="monospace", fontsize=8, transform=ax.transAxes)


def _confusion(ax, result, codes, title) -> None:
    n_rows = len(result.query_classes_present)
    labels = [codes[str(c)] for c in result.classes]
    ax.imshow(result.confusion[:n_rows], cmap="Greys", vmin=0.0, vmax=1.0, aspect="auto", interpolation="nearest")
    ax.set_xticks(range(len(labels)), labels, rotation=90, fontsize=7)
    ax.set_yticks(range(n_rows), labels[:n_rows], fontsize=7)
    ax.set_ylabel(title, fontsize=14)
    ax.tick_params(length=0)


def _distribution(ax, result) -> None:
    counts = result.true_match_distribution
    ax.bar(np.arange(len(counts)), counts, color="0.35", width=0.8)
    ax.set_xticks(range(len(counts)))
    ax.tick_params(labelsize=7)
    ax.set_xlabel(f"true matches in the top {result.top}", fontsize=8)
    ax.set_ylabel("queries", fontsize=8)
    ax.spines[["top", "right"]].set_visible(False)


def _f_table(ax, evaluations, codes) -> None:
    ax.axis("off")
    ax.set_title("(c) averaged maximum F-measure", loc="left", fontsize=11)
    first = next(iter(evaluations.values()))
    columns = [codes[str(c)] for c in first.query_classes_present] + ["avg"]
    cells = [[f"{v:.2f}" for v in result.class_max_f] + [f"{result.mean_max_f:.2f}"]
             for result in evaluations.values()]
    cells.append([f"{v:.2f}" for v in first.chance] + [f"{first.mean_chance:.2f}"])  # a random ranking, T of N
    table = ax.table(cellText=cells, rowLabels=[_MATH_TITLES[fs] for fs in evaluations] + ["chance"],
                     colLabels=columns,
                     loc="upper center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1.0, 1.4)
    for (row, col), cell in table.get_celld().items():
        if row > 0 and col == len(columns) - 1:
            cell.set_text_props(fontweight="bold")


def write_figure(path: str | Path, evaluations: dict, codes: dict, title: str = "") -> Path:
    """Write the Fig. 4-like PNG of ``evaluations`` (feature set -> Evaluation) to ``path``.

    ``codes`` maps class names to the short codes shown on the axes.
    """
    # The Agg canvas directly, not pyplot: no global backend switch, safe beside a Qt GUI.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.gridspec import GridSpec

    sets = list(evaluations)
    first = evaluations[sets[0]]
    fig = Figure(figsize=(12, 3.4 * len(sets) + 2.4), dpi=110)
    FigureCanvasAgg(fig)
    grid = GridSpec(len(sets) + 1, 3, figure=fig, width_ratios=[1.0, 1.6, 1.1],
                    height_ratios=[3.4] * len(sets) + [1.8], hspace=0.55, wspace=0.35)
    _class_list(fig.add_subplot(grid[0:len(sets), 0]), [str(c) for c in first.classes], codes)
    for row, fs in enumerate(sets):
        ax = fig.add_subplot(grid[row, 1])
        if row == 0:
            ax.set_title(f"(b) confusion among the top {first.top} (rows: query class)", loc="left", fontsize=11)
        _confusion(ax, evaluations[fs], codes, _MATH_TITLES[fs])
        hist = fig.add_subplot(grid[row, 2])
        if row == 0:
            hist.set_title("true-match distribution", loc="left", fontsize=11)
        _distribution(hist, evaluations[fs])
    _f_table(fig.add_subplot(grid[len(sets), :]), evaluations, codes)
    if title:
        fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", bbox_inches="tight")
    return path
