"""The degradation plot: averaged maximum F-measure of fixed settings as each sensor error grows (PNG, Agg)."""

from __future__ import annotations

from pathlib import Path


def write_degradation_figure(path: str | Path, curves: dict, levels, title: str = "") -> Path:
    """One panel per error kind, one line per setting.

    Parameters
    ----------
    curves : dict
        Error kind -> setting name -> averaged maximum F-measure per level
        (:func:`app.experiments.hdm05.protocol.degradation`).
    levels : sequence of float
        The x values (1 = the stated realistic level of each kind).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kinds = list(curves)
    fig = Figure(figsize=(3.3 * len(kinds), 3.6), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(kinds), sharey=True, squeeze=False)[0]
    styles = {}
    for ax, kind in zip(axes, kinds):
        for name, values in curves[kind].items():
            dashed = name.startswith("classical")  # the paper's setting, for reference
            line, = ax.plot(levels, values, marker="o", markersize=3, linestyle="--" if dashed else "-",
                            color=styles.get(name), label=name)
            styles.setdefault(name, line.get_color())
        ax.set_title(kind, fontsize=8)
        ax.set_xlabel("error level (1 = realistic)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.spines[["top", "right"]].set_visible(False)
    axes[0].set_ylabel("averaged maximum F (query actors)", fontsize=8)
    axes[0].set_ylim(0.4, 1.0)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(3, len(labels)), fontsize=7, frameon=False)
    fig.subplots_adjust(bottom=0.32, top=0.85, wspace=0.12)
    if title:
        fig.suptitle(title, fontsize=9, x=0.01, ha="left")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
