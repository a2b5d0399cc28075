"""The plot grid of the plots panel: per entry of :data:`~app.ui.plots.spec.PLOTS` a legend row, a plot, its
curves and its frame cursor, built once in the panel's ``pg.GraphicsLayoutWidget``.

:func:`build_grid` only makes the pyqtgraph items (axes, pens, caches, links);
what they show and when (the session's file, the overlay, the live stream, the
cursor sync) is the panel's (:class:`~app.ui.plots.panel.PlotsPanel`).  Rows of
the layout: ``2 * i`` the legend of plot ``i``, ``2 * i + 1`` the plot; the
plots share one x axis (linked to the first), in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGraphicsItem

from app.ui.plots.spec import PLOTS

AXIS_WIDTH_PX = 62


class FrameCursor(pg.InfiniteLine):
    """The frame cursor of a plot.  It is added with ``ignoreBounds``, so its moves cannot change the plot's
    range; telling the view box anyway made every frame change recompute the auto-range over all curves."""

    def informViewBoundsChanged(self) -> None:  # noqa: N802 - pyqtgraph override
        pass


@dataclass
class PlotGrid:
    """The items of the grid, by plot key (``PLOTS``' first column).

    ``curves`` is keyed ``(plot key, f"{field}{column}{source}")``, source ``"virtual"`` (the document's own
    curve, solid) or ``"measured"`` (the overlay's, dashed); ``cursors`` are in plot order.
    """

    plots: dict[str, pg.PlotItem] = field(default_factory=dict)
    legends: dict[str, pg.LegendItem] = field(default_factory=dict)
    curves: dict[tuple[str, str], pg.PlotDataItem] = field(default_factory=dict)
    cursors: list[FrameCursor] = field(default_factory=list)


def build_grid(graphics: pg.GraphicsLayoutWidget) -> PlotGrid:
    """Add the legends, plots, (empty) curves and frame cursors of :data:`PLOTS` to ``graphics``."""
    grid = PlotGrid()
    first = None
    for row, (key, title, unit, curves) in enumerate(PLOTS):
        # No plot title: titles are LabelItems inside the layout, and twice a test run stalled in a
        # LabelItem resize loop; the axis label carries the name instead.
        # a row above the plot, never on the curves; 7 pt so that the six acceleration entries fit
        # 1280x720 in one row; where they do not, the panel's _fit_legends puts the overlay's in a second row
        legend = pg.LegendItem(colCount=2 * len(curves), labelTextSize="7pt", verSpacing=-6, horSpacing=6)
        graphics.addItem(legend, row=2 * row, col=0)
        grid.legends[key] = legend
        plot = graphics.addPlot(row=2 * row + 1, col=0)
        plot.setLabel("left", f"{title} ({unit})")
        # A fixed axis width: with X-linked views, tick labels of changing width resized the views,
        # which re-ranged the linked ones, and so on; that repaint loop held the GIL and starved the
        # loader threads (seen as a stalled load in the tests).  It also aligns the three plots.
        plot.getAxis("left").setWidth(AXIS_WIDTH_PX)
        plot.showGrid(x=True, y=True, alpha=0.25)
        plot.setDownsampling(auto=True, mode="peak")
        plot.setClipToView(True)
        if first is None:
            first = plot
        else:
            plot.setXLink(first)
        plot.getAxis("bottom").enableAutoSIPrefix(False)  # seconds on every linked plot, whatever the range
        plot.getAxis("left").enableAutoSIPrefix(False)  # degrees and m/s², never "(x0.001)"
        if row == len(PLOTS) - 1:
            plot.setLabel("bottom", "time (s)")
        _add_curves(grid, key, plot, curves)
        for side in ("left", "bottom"):
            # Cached as pixmaps: the axes draw the grid over the whole plot, so without a cache every
            # cursor move replayed all ticks and grid lines of six axes (~10 ms a frame, llvmpipe host).
            plot.getAxis(side).setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        cursor = FrameCursor(pos=0.0, angle=90, movable=True, pen=pg.mkPen("#444", width=1.5),
                             hoverPen=pg.mkPen("#ff8c00", width=3))
        cursor.setZValue(20)
        plot.addItem(cursor, ignoreBounds=True)
        grid.cursors.append(cursor)
        grid.plots[key] = plot
    return grid


def _add_curves(grid: PlotGrid, key: str, plot: pg.PlotItem, curves: tuple) -> None:
    """Two empty curves per entry of ``curves`` (``PLOTS``' last column): the document's and the overlay's."""
    for field_name, column, name, colour, dark in curves:
        for source, colour_of, style in (("virtual", colour, Qt.PenStyle.SolidLine),
                                         ("measured", dark, Qt.PenStyle.DashLine)):
            pen = pg.mkPen(colour_of, width=1.6 if source == "virtual" else 1.3, style=style)
            # "virtual" is the document's own curve, "measured" the overlay's (listed only while shown)
            curve = plot.plot([], [], pen=pen)
            curve.opts["name"] = name
            # Cached as a pixmap: a moving cursor then repaints from the cache, not the whole path.
            curve.curve.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
            grid.curves[(key, f"{field_name}{column}{source}")] = curve
