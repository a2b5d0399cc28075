"""Exports: the 3D view as PNG, the visible plots as PNG and as CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.ui.plots.panel import PlotsPanel
from app.ui.view3d.view import View3D


def export_view_png(view: View3D, path: str | Path) -> Path:
    """Render the 3D view into ``path`` (PNG), at the widget's size."""
    path = Path(path)
    view.plotter.render()
    view.plotter.screenshot(str(path))
    return path


def export_plots_png(plots: PlotsPanel, path: str | Path) -> Path:
    """The plots as they are on screen."""
    path = Path(path)
    if not plots.graphics.grab().save(str(path), "PNG"):
        raise OSError(f"{path}: could not write the PNG file")
    return path


def export_plots_csv(plots: PlotsPanel, path: str | Path) -> Path:
    """The plotted signals inside the visible time range: a ``time_s`` column, then one per curve.

    Angles are in degrees, accelerations in m/s²; gaps are empty fields.
    """
    path = Path(path)
    names, values = plots.visible_table()
    sensor = plots.session.sensor
    with open(path, "w", encoding="utf-8", newline="") as handle:
        handle.write(f"# sensor: {sensor}\n")
        handle.write(",".join(names) + "\n")
        for row in values:
            handle.write(",".join("" if not np.isfinite(v) else f"{v:.6g}" for v in row) + "\n")
    return path
