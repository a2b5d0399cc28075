"""The layers of a 3D view: what panels draw besides the open document (see :mod:`app.ui.view3d.layers`).

:class:`LayerStack` is composed into :class:`~app.ui.view3d.view.View3D` and
keeps them: attaches the layers to show (of several covering layers only the
one of highest priority), takes the document's body and floor out of the
renderer under a covering layer and aims the camera at its view, and puts them
back when it is removed.  It works only with what it is given (the plotter, the
body scene, the static actors, and callbacks to the view); it reads nothing of
the view.  An inertial recording on its own is drawn through the same mechanism
(:data:`SENSOR_FRAMES`, :meth:`LayerStack.show_sensor_frames`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from app.ui.view3d.layers import SceneLayer
from app.ui.view3d.live_figure import LiveFigureLayer

SENSOR_FRAMES = "sensor frames"  # the layer that draws an inertial-only document


class LayerStack:
    """The named layers of one 3D view.

    Parameters
    ----------
    plotter
        The view's pyvista plotter (layers attach to it; its camera is aimed at a covering layer's view).
    scene : BodyScene
        The document's body, hidden under a covering layer.
    static_actors : list
        The floor and world axes (the view's list; the view may refill it), taken out under a covering layer.
    uncovered : callable
        ``uncovered()`` when the last covering layer went (the view reframes its document, if any).
    changed : callable
        ``changed(camera_moved)`` after the layers shown changed (the view renders, forgets cached bounds
        and, when ``camera_moved``, its follow anchor).
    """

    def __init__(self, plotter, scene, static_actors: list, uncovered: Callable[[], None],
                 changed: Callable[[bool], None]):
        self.plotter, self.scene, self.static_actors = plotter, scene, static_actors
        self.uncovered, self.changed = uncovered, changed
        self._layers: dict[str, SceneLayer] = {}
        self._frame_quats: np.ndarray | None = None  # (T, S, 4) of an inertial-only document

    def __contains__(self, name: str) -> bool:
        return name in self._layers

    def __getitem__(self, name: str) -> SceneLayer:
        return self._layers[name]

    def names(self) -> list[str]:
        return list(self._layers)

    def show_sensor_frames(self, doc, frame: int) -> None:
        """An inertial recording has no body and no positions: draw its sensors' frames on the reference pose
        (a covering layer, so no empty floor), rotated by the recorded orientations frame by frame.
        ``doc`` None or any other document: no such layer."""
        if doc is not None and doc.body is None and doc.triads is None and doc.sensor_names:
            self._frame_quats = np.stack([track.quat for track in doc.sensors.sensors], axis=1)  # (T, S, 4)
            layer = self.add(SENSOR_FRAMES, LiveFigureLayer(doc.sensor_names, prefix="frames"))
            layer.show(self._frame_quats[frame])
        else:
            self._frame_quats = None
            self.remove(SENSOR_FRAMES, render=False)

    def show_frame(self, frame: int) -> None:
        """Turn the sensor frames of an inertial-only document to ``frame``."""
        if self._frame_quats is not None and SENSOR_FRAMES in self._layers:
            self._layers[SENSOR_FRAMES].show(self._frame_quats[frame])

    def add(self, name: str, layer: SceneLayer) -> SceneLayer:
        """Show ``layer`` under ``name`` (replacing a layer of that name); returns it."""
        self.remove(name, render=False)
        self._layers[name] = layer
        self.apply()
        return layer

    def remove(self, name: str, render: bool = True) -> None:
        """Remove layer ``name`` (no-op if absent); a body it covered comes back, framed."""
        layer = self._layers.pop(name, None)
        if layer is None:
            return
        if layer.attached:
            layer.detach()
        if layer.covers_body:
            self.apply()
            if self.covering() is None:
                self.uncovered()
        if render:
            self.changed(False)

    def covering(self) -> SceneLayer | None:
        """The covering layer shown: the highest priority, the latest added among equals."""
        covering = [layer for layer in self._layers.values() if layer.covers_body]
        return max(reversed(covering), key=lambda layer: layer.priority) if covering else None

    def apply(self) -> None:
        """Attach the layers to show (one covering layer at most), hide the document's actors under a covering
        layer and take its camera; or show them again."""
        cover = self.covering()
        for layer in self._layers.values():
            show = not layer.covers_body or layer is cover
            if show and not layer.attached:
                layer.attach(self.plotter)
            elif not show and layer.attached:
                layer.detach()
        self.scene.set_shown(cover is None)
        renderer = self.plotter.renderer
        for actor in self.static_actors:
            (renderer.RemoveViewProp if cover is not None else renderer.AddViewProp)(actor)
        moved = cover is not None and cover.view is not None
        if moved:
            self.plotter.view_vector(cover.view.direction, viewup=cover.view.up)
            self.plotter.reset_camera(bounds=cover.view.bounds)
        self.changed(moved)
