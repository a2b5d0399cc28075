"""The live figure layer: a reference body with one sensor triad per connected sensor.

Shown by the capture preview (and by whatever else draws a live stream, e.g. live
recognition) through :meth:`View3D.add_layer`; it covers the open document's
body, so the view hides that while the layer is shown and frames the reference
pose instead.  :meth:`LiveFigureLayer.show` rotates the triads in place; the
caller then asks the view to :meth:`~app.ui.view3d.view.View3D.render`.
"""

from __future__ import annotations

import numpy as np

from app.ui.view3d.layers import LayerView, SceneLayer
from app.ui.view3d.sensor_figure import SensorFigure

LIVE_VIEW = LayerView(direction=(1, -1.2, 0.5), up=(0, 0, 1), bounds=(-0.6, 0.6, -0.6, 0.6, 0.0, 1.8))


class LiveFigureLayer(SceneLayer):
    """Triads of sensors ``names`` (body places, bus order) on the reference pose."""

    covers_body = True
    view = LIVE_VIEW

    def __init__(self, names, prefix: str = "live", priority: int = 0):
        super().__init__()
        self.priority = priority
        self.names = tuple(names)
        self.prefix = prefix
        self.figure: SensorFigure | None = None
        self._last: np.ndarray | None = None

    def attach(self, plotter) -> None:
        super().attach(plotter)
        self.figure = SensorFigure(plotter, self.names, prefix=self.prefix)
        if self._last is not None:
            self.figure.show(self._last)

    def detach(self) -> None:
        if self.figure is not None:
            self.figure.remove()
            self.figure = None
        super().detach()

    def show(self, quat: np.ndarray) -> None:
        """Rotate the triads to ``quat`` (D, 4), (w, x, y, z) sensor -> global; NaN rows keep their pose."""
        self._last = np.asarray(quat, dtype=float)
        if self.figure is not None:
            self.figure.show(self._last)

    # what tests and the preview read of the figure
    @property
    def updates(self) -> int:
        return self.figure.updates if self.figure is not None else 0

    @property
    def triads(self):
        return self.figure.triads

    @property
    def origins(self) -> np.ndarray:
        return self.figure.origins
