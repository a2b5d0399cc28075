"""The sensor-subset figure of the reconstruction benchmark (matplotlib Agg canvas, no pyplot).

Bars per unit subset: mean joint position error of the reconstruction with
orientation + acceleration and with acceleration only, the nearest single frame
beside each, and the same run's oracle and database mean pose as lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.io.atomic import atomic_write


def subset_figure(rows: list[tuple[str, float, float, float, float]], oracle: float, mean_pose: float,
                  path: Path) -> Path:
    """Write the figure.

    Parameters
    ----------
    rows : list of (subset name, orientation+acc cm, acc-only cm, nearest (orientation+acc) cm, nearest (acc) cm)
    oracle, mean_pose : float
        cm, the same motions' baselines.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.4), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(rows))
    width = 0.2
    series = [("reconstruction, orientation + acc.", 1, "#1f5fa8"), ("nearest frame, orientation + acc.", 3, "#8fb4de"),
              ("reconstruction, acc. only", 2, "#b5532a"), ("nearest frame, acc. only", 4, "#e6b09a")]
    for n, (label, column, colour) in enumerate(series):
        ax.bar(x + (n - 1.5) * width, [r[column] for r in rows], width, label=label, color=colour)
    ax.axhline(oracle, color="black", linestyle="--", linewidth=1, label=f"oracle (5 units) {oracle:.1f} cm")
    ax.axhline(mean_pose, color="grey", linestyle=":", linewidth=1, label=f"database mean pose {mean_pose:.1f} cm")
    ax.set_xticks(x, [r[0].replace(" (", "\n(").replace(", ", ",\n") for r in rows], fontsize=7)
    ax.set_ylabel("mean joint position error (cm)")
    ax.set_title("Reconstruction from unit subsets, HDM05 leave one actor out", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.set_ylim(0, mean_pose * 1.25)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", bbox_inches="tight")
    return path
