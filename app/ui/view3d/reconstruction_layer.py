"""The reconstructed body of a live device in the 3D view, with its units on it and a confidence read-out.

A covering layer (:mod:`app.ui.view3d.layers`) above the capture preview's
reference figure: while it is shown the view hides the open file's body and
the preview's figure and frames a standing person.  :meth:`ReconstructionLayer.show`
moves the bones, joints and the units' triads in place (the actors are made
once) and sets the read-out; the caller asks the view to render.  A body that
matches nothing in the library is drawn grey under the words
"no similar motion in the library".

The layer notes when each shown pose was really rendered (the render window's
``EndEvent``), so the latency from a sample to its pose on screen can be
measured (benchmarks/bench_live_reconstruction.py, the GUI test).
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
import pyvista as pv

from app.core import rotations
from app.state.capture.reconstruction import NOT_SIMILAR, LivePose
from app.ui.view3d.layers import LayerView, SceneLayer
from app.ui.view3d.scene import TRIAD_RGB
from app.ui.view3d.sensor_figure import TRIAD_LENGTH_M

RECONSTRUCTION_VIEW = LayerView(direction=(1, -1.2, 0.45), up=(0, 0, 1), bounds=(-0.55, 0.55, -0.55, 0.55, 0.0, 1.9))
SIMILAR_COLOR = "#2f6db5"
NOT_SIMILAR_COLOR = "#a8adb3"
TEXT_COLOR = "#1d2733"
WARNING_COLOR = "#c0392b"
FLOOR_COLOR = "#d9dee4"


def readout(pose: LivePose, library: str = "") -> str:
    """The read-out line of a pose."""
    if not pose.similar:
        return f"{NOT_SIMILAR.upper()}\n(the body shown is the nearest, confidence 0)"
    text = f"reconstructed body · confidence {pose.confidence:.2f}"
    if pose.held:
        text += f"\nno data from {', '.join(pose.held)}: held, the body goes on with the other units"
    return text + (f"\nlibrary: {library}" if library else "")


class ReconstructionLayer(SceneLayer):
    """Bones ``edges`` (E, 2) between B joints and S unit triads, updated by :meth:`show`."""

    covers_body = True
    view = RECONSTRUCTION_VIEW

    def __init__(self, edges: np.ndarray, n_joints: int, sensor_names, library: str = "", priority: int = 20):
        super().__init__()
        self.priority = priority
        self.edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        self.n_joints = int(n_joints)
        self.sensor_names = tuple(sensor_names)
        self.library = library
        self.actors: dict = {}
        self.pose: LivePose | None = None
        self.shown = 0
        self.rendered: deque = deque(maxlen=4000)  # (pose, monotonic time its render ended): 40 s at 100 Hz
        self._pending: LivePose | None = None
        self._observer = None

    def attach(self, plotter) -> None:
        super().attach(plotter)
        s = len(self.sensor_names)
        self.body = pv.PolyData(np.zeros((self.n_joints, 3)))
        self.body.lines = np.column_stack([np.full(len(self.edges), 2), self.edges]).ravel()
        self.triads = pv.PolyData()  # lines only: a points constructor would add a vertex cell per point
        self.triads.points = np.zeros((4 * s, 3))
        self.triads.lines = np.array([[2, 4 * k, 4 * k + a] for k in range(s) for a in (1, 2, 3)], np.int64).ravel()
        self.triads.cell_data["rgb"] = np.tile(TRIAD_RGB, (s, 1))
        floor = pv.Disc(center=(0.0, 0.0, 0.0), inner=0.0, outer=0.6, c_res=48)
        add = dict(pickable=False, reset_camera=False)
        self.actors = {
            "floor": plotter.add_mesh(floor, color=FLOOR_COLOR, name="reconstruction_floor", **add),
            "bones": plotter.add_mesh(self.body, color=SIMILAR_COLOR, line_width=6, name="reconstruction_bones",
                                      **add),
            "joints": plotter.add_mesh(self.body, color=SIMILAR_COLOR, point_size=9, render_points_as_spheres=True,
                                       style="points", name="reconstruction_joints", **add),
            "triads": plotter.add_mesh(self.triads, scalars="rgb", rgb=True, line_width=5,
                                       name="reconstruction_triads", **add),
            "text": plotter.add_text("reconstruction: waiting for the first frame", position="upper_left",
                                     font_size=12, color=TEXT_COLOR, name="reconstruction_text"),
        }
        if plotter.render_window is not None:
            self._observer = plotter.render_window.AddObserver("EndEvent", self._on_rendered)
        if self.pose is not None:
            self.show(self.pose)

    def detach(self) -> None:
        if self.plotter is not None:
            if self._observer is not None and self.plotter.render_window is not None:
                self.plotter.render_window.RemoveObserver(self._observer)
            for actor in self.actors.values():
                self.plotter.remove_actor(actor, render=False)
        self.actors, self._observer = {}, None
        super().detach()

    def _on_rendered(self, *_args) -> None:
        if self._pending is not None:
            self.rendered.append((self._pending, time.monotonic()))
            self._pending = None

    def show(self, pose: LivePose) -> None:
        """Move the body and the triads to ``pose``; set the read-out and colours."""
        self.pose = pose
        if not self.attached:
            return
        self.body.points[:] = pose.joints
        self.body.GetPoints().Modified()
        points = np.repeat(pose.sensor_positions, 4, axis=0)
        for k, quat in enumerate(pose.sensor_quats[:len(self.sensor_names)]):
            if np.isfinite(quat).all():
                points[4 * k + 1:4 * k + 4] += rotations.rotate(np.broadcast_to(quat, (3, 4)),
                                                                np.eye(3) * TRIAD_LENGTH_M)
        self.triads.points[:] = points
        self.triads.GetPoints().Modified()
        colour = SIMILAR_COLOR if pose.similar else NOT_SIMILAR_COLOR
        for name in ("bones", "joints"):
            self.actors[name].prop.color = colour
        text = self.actors["text"]
        text.SetText(2, readout(pose, self.library))
        text.GetTextProperty().SetColor(pv.Color(TEXT_COLOR if pose.similar else WARNING_COLOR).float_rgb)
        self.shown += 1
        self._pending = pose

    @property
    def readout_text(self) -> str:
        return self.actors["text"].GetText(2) if "text" in self.actors else ""
