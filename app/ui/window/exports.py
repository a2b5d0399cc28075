"""Exports: the 3D view as PNG, the visible plots as PNG and as CSV.

The PNG exports render widgets, so they run on the GUI thread; the CSV export takes
the visible table there and returns the job that writes it
(:func:`app.state.exports.write_table_csv`, atomic), which the window runs in a worker.
"""

from __future__ import annotations

from pathlib import Path

from app.state.exports import write_table_csv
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


def export_plots_csv(plots: PlotsPanel, path: str | Path):
    """The plotted signals inside the visible time range: a ``time_s`` column, then one per curve.

    Angles are in degrees, accelerations in m/s²; gaps are empty fields.  Takes the table now
    (GUI thread) and returns the job ``job(state) -> Path`` that writes it, for a worker.
    """
    path = Path(path)
    names, values = plots.visible_table()
    comment = f"sensor: {plots.session.sensor}"
    return lambda _state: write_table_csv(path, names, values, comment)
