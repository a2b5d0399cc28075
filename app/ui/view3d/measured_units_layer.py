"""The measured units' frames drawn on the take, while a recording is drawn over it.

:class:`MeasuredUnitsLayer` is a non-covering layer (:mod:`app.ui.view3d.layers`):
one triad per measured unit at its virtual sensor's origin, turned by the
measured orientation, drawn paler and longer than the take's own triads so the
two can be told apart.  :class:`MeasuredUnits` subscribes to the session: it
shows the layer while the session has an overlay (an Xsens recording opened
beside a take, or the recording of an opened reconstruction result) and moves
it with the frame; the triads are computed by
:func:`app.state.measured_units.measured_triads` when the overlay or its offset
changes (milliseconds, like the overlay's curves).
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from PySide6.QtCore import QObject

from app.state.measured_units import measured_triads
from app.ui.view3d.layers import SceneLayer
from app.ui.view3d.scene import TRIAD_RGB

LAYER = "measured units"
MEASURED_RGB = (TRIAD_RGB.astype(float) * 0.45 + 255 * 0.55).astype(np.uint8)  # the triad colours, paler
SCALE = 1.6  # measured axes this much longer than the virtual ones: both stay visible where they agree


class MeasuredUnitsLayer(SceneLayer):
    """Triads of ``names`` from (S, 4, 3) frames given to :meth:`show`."""

    def __init__(self, names):
        super().__init__()
        self.names = tuple(names)
        self.actor = None
        self.mesh: pv.PolyData | None = None
        self._last: np.ndarray | None = None

    def attach(self, plotter) -> None:
        super().attach(plotter)
        s = len(self.names)
        self.mesh = pv.PolyData()  # lines only
        self.mesh.points = np.zeros((4 * s, 3))
        self.mesh.lines = np.array([[2, 4 * k, 4 * k + a] for k in range(s) for a in (1, 2, 3)], np.int64).ravel()
        self.mesh.cell_data["rgb"] = np.tile(MEASURED_RGB, (s, 1))
        self.actor = plotter.add_mesh(self.mesh, scalars="rgb", rgb=True, line_width=3, name="measured_units",
                                      pickable=False, reset_camera=False)
        if self._last is not None:
            self.show(self._last)

    def detach(self) -> None:
        if self.plotter is not None and self.actor is not None:
            self.plotter.remove_actor(self.actor, render=False)
        self.actor = self.mesh = None
        super().detach()

    def show(self, triads: np.ndarray) -> None:
        """Move the triads to (S, 4, 3) ``triads``; a unit without data in this frame collapses to its origin."""
        self._last = np.asarray(triads, dtype=float)
        if self.mesh is None:
            return
        origin = np.nan_to_num(self._last[:, :1])
        ends = origin + SCALE * (self._last - self._last[:, :1])
        points = np.where(np.isfinite(ends), ends, origin)
        self.mesh.points[:] = points.reshape(-1, 3)
        self.mesh.GetPoints().Modified()


class MeasuredUnits(QObject):
    """Shows :class:`MeasuredUnitsLayer` in ``view`` (a View3D) while ``session`` has an overlay."""

    def __init__(self, session, view, parent: QObject | None = None):
        super().__init__(parent)
        self.session, self.view = session, view
        self.triads: np.ndarray | None = None  # (T, S, 4, 3) of the overlay shown
        self.layer: MeasuredUnitsLayer | None = None
        session.measuredChanged.connect(self._on_overlay)
        session.offsetChanged.connect(lambda _offset: self._on_overlay())
        session.motionChanged.connect(self._on_overlay)
        session.frameChanged.connect(self._on_frame)

    def _on_overlay(self) -> None:
        doc, overlay = self.session.document, self.session.overlay
        if overlay is None or doc is None or doc.sensors is None or doc.triads is None:
            self.triads, self.layer = None, None
            self.view.remove_layer(LAYER)
            return
        names, self.triads = measured_triads(overlay, doc.sensors)
        if self.triads is None or not names:
            self.layer = None
            self.view.remove_layer(LAYER)
            return
        self.layer = self.view.add_layer(LAYER, MeasuredUnitsLayer(names))
        self._on_frame(self.session.frame)

    def _on_frame(self, frame: int) -> None:
        if self.layer is not None and self.triads is not None and 0 <= frame < len(self.triads):
            self.layer.show(self.triads[frame])
            self.view.render()
