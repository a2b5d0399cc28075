"""The plots' side of the shared time ranges (:class:`app.state.time_range.TimeRange`).

:class:`RangeOverlay` draws a model's span as a draggable region on one plot and
writes the user's drags back to the model; :class:`ViewRangeWriter` keeps a
model at the time range a plot shows.  The plots panel owns both; other panels
use only the models.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import QObject

from app.state.time_range import TimeRange
from app.ui.models import listen

QUERY_BRUSH = (80, 160, 80, 50)


class RangeOverlay(QObject):
    """``model``'s span drawn on ``plot`` (a pyqtgraph PlotItem) while the model is shown.

    The region is made at the first shown span (so a window that never asks for one has none), never
    changes the plot's range (``ignoreBounds``), and a drag sets the model's span.
    """

    def __init__(self, plot, model: TimeRange, brush=QUERY_BRUSH, parent: QObject | None = None):
        super().__init__(parent)
        self.plot, self.model, self.brush = plot, model, brush
        self.region: pg.LinearRegionItem | None = None
        self._drawing = False
        listen(self, model, self._on_model)
        self._draw()

    def _on_model(self, _event: str, _value) -> None:
        self._draw()

    def _draw(self) -> None:
        span, shown = self.model.span, self.model.shown
        if self.region is None:
            if not shown or span is None:
                return
            self.region = pg.LinearRegionItem(values=span, brush=pg.mkBrush(*self.brush))
            self.region.setZValue(-5)
            self.region.sigRegionChanged.connect(self._on_dragged)
            self.plot.addItem(self.region, ignoreBounds=True)
        self._drawing = True
        try:
            if span is not None:
                self.region.setRegion(span)
            self.region.setVisible(shown and span is not None)
        finally:
            self._drawing = False

    def _on_dragged(self) -> None:
        if not self._drawing:
            self.model.set_span(*self.region.getRegion())

    @property
    def visible(self) -> bool:
        """Whether the region is drawn now."""
        return self.region is not None and self.region.isVisible()


class ViewRangeWriter(QObject):
    """Keeps ``model``'s span at the time range ``plot`` shows (seconds; the plots' x axes are linked)."""

    def __init__(self, plot, model: TimeRange, parent: QObject | None = None):
        super().__init__(parent)
        self.plot, self.model = plot, model
        plot.sigXRangeChanged.connect(self._write)
        self._write()
        model.set_shown(True)

    def _write(self, *_args) -> None:
        start, stop = self.plot.viewRange()[0]
        self.model.set_span(start, stop)
