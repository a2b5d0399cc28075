"""The layers of a 3D view: what panels draw besides the open document (see :mod:`app.ui.view3d.layers`).

:class:`LayerHost` is the part of :class:`~app.ui.view3d.view.View3D` that keeps
them: attaches the layers to show (of several covering layers only the one of
highest priority), takes the document's body and floor out of the renderer under
a covering layer and aims the camera at its view, and puts them back when it is
removed.  An inertial recording on its own is drawn through the same mechanism
(:data:`SENSOR_FRAMES`).
"""

from __future__ import annotations

import numpy as np

from app.ui.view3d.layers import SceneLayer
from app.ui.view3d.live_figure import LiveFigureLayer

SENSOR_FRAMES = "sensor frames"  # the layer that draws an inertial-only document


class LayerHost:
    """Mixin of View3D; expects ``plotter``, ``scene``, ``session``, ``_static``, ``camera_preset``, ``render``."""

    def _init_layers(self) -> None:
        self.layers: dict[str, SceneLayer] = {}
        self._frame_quats: np.ndarray | None = None  # (T, S, 4) of an inertial-only document

    def _show_sensor_frames(self, doc) -> None:
        """An inertial recording has no body and no positions: draw its sensors' frames on the reference pose
        (a covering layer, so no empty floor), rotated by the recorded orientations frame by frame."""
        if doc.body is None and doc.triads is None and doc.sensor_names:
            self._frame_quats = np.stack([track.quat for track in doc.sensors.sensors], axis=1)  # (T, S, 4)
            layer = self.add_layer(SENSOR_FRAMES, LiveFigureLayer(doc.sensor_names, prefix="frames"))
            layer.show(self._frame_quats[self.session.frame])
        else:
            self._frame_quats = None
            self.remove_layer(SENSOR_FRAMES, render=False)

    def add_layer(self, name: str, layer: SceneLayer) -> SceneLayer:
        """Show ``layer`` under ``name`` (replacing a layer of that name); returns it."""
        self.remove_layer(name, render=False)
        self.layers[name] = layer
        self._apply_layers()
        return layer

    def remove_layer(self, name: str, render: bool = True) -> None:
        """Remove layer ``name`` (no-op if absent); a body it covered comes back, framed."""
        layer = self.layers.pop(name, None)
        if layer is None:
            return
        covered = layer.covers_body
        if layer.attached:
            layer.detach()
        if covered:
            self._apply_layers()
            if self._covering_layer() is None and self.session.document is not None:
                self.camera_preset("reset")
        if render:
            self.render()

    def _covering_layer(self) -> SceneLayer | None:
        """The covering layer shown: the highest priority, the latest added among equals."""
        covering = [layer for layer in self.layers.values() if layer.covers_body]
        return max(reversed(covering), key=lambda layer: layer.priority) if covering else None

    def _apply_layers(self) -> None:
        """Attach the layers to show (one covering layer at most), hide the document's actors under a covering
        layer and take its camera; or show them again."""
        cover = self._covering_layer()
        self._clip_bounds = None  # other actors are drawn: the follow camera's clipping bounds change
        for layer in self.layers.values():
            show = not layer.covers_body or layer is cover
            if show and not layer.attached:
                layer.attach(self.plotter)
            elif not show and layer.attached:
                layer.detach()
        self.scene.set_shown(cover is None)
        renderer = self.plotter.renderer
        for actor in self._static:
            (renderer.RemoveViewProp if cover is not None else renderer.AddViewProp)(actor)
        if cover is not None and cover.view is not None:
            self.plotter.view_vector(cover.view.direction, viewup=cover.view.up)
            self.plotter.reset_camera(bounds=cover.view.bounds)
            self._follow_anchor = None
        self.render()
