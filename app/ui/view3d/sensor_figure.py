"""Sensor triads on a standing reference body: how the 3D views draw a recording that has no body of its own.

:class:`SensorFigure` draws a standing reference body and one RGB triad per
sensor at its body place, rotated by the sensor's orientation; its actors are
made once and updated in place (``points[:] = ...``), so a 30-60 Hz timer costs
one render.  Used for the live preview, inertial-only files and paired playback.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv

from app.core import rotations
from app.ui.view3d.scene import TRIAD_RGB

TRIAD_LENGTH_M = 0.15
FIGURE_COLOR = "#9aa4b1"
# A standing person facing +X (metres, Z up): the joints the five sensors sit between.
JOINTS = {
    "head": (0.0, 0.0, 1.70), "neck": (0.0, 0.0, 1.50), "pelvis": (0.0, 0.0, 1.00),
    "lshoulder": (0.0, 0.20, 1.45), "lelbow": (0.0, 0.24, 1.17), "lwrist": (0.0, 0.26, 0.92),
    "rshoulder": (0.0, -0.20, 1.45), "relbow": (0.0, -0.24, 1.17), "rwrist": (0.0, -0.26, 0.92),
    "lhip": (0.0, 0.10, 0.95), "lknee": (0.0, 0.11, 0.52), "lankle": (0.0, 0.12, 0.08),
    "rhip": (0.0, -0.10, 0.95), "rknee": (0.0, -0.11, 0.52), "rankle": (0.0, -0.12, 0.08),
}
BONES = (("head", "neck"), ("neck", "pelvis"), ("neck", "lshoulder"), ("lshoulder", "lelbow"),
         ("lelbow", "lwrist"), ("neck", "rshoulder"), ("rshoulder", "relbow"), ("relbow", "rwrist"),
         ("pelvis", "lhip"), ("lhip", "lknee"), ("lknee", "lankle"), ("pelvis", "rhip"), ("rhip", "rknee"),
         ("rknee", "rankle"))
# Where each body place's sensor is drawn (middle of its limb; in front of the pelvis for the hip).
PLACES = {"hip": ("pelvis", "pelvis", (0.08, 0.0, 0.0)), "left_lower_arm": ("lelbow", "lwrist", (0.0, 0.04, 0.0)),
          "right_lower_arm": ("relbow", "rwrist", (0.0, -0.04, 0.0)),
          "left_lower_leg": ("lknee", "lankle", (0.04, 0.0, 0.0)),
          "right_lower_leg": ("rknee", "rankle", (0.04, 0.0, 0.0))}


def place_position(name: str, index: int) -> np.ndarray:
    """(3,) where sensor ``name`` is drawn; unknown places stand in a row beside the body."""
    if name in PLACES:
        a, b, offset = PLACES[name]
        return (np.add(JOINTS[a], JOINTS[b]) / 2 + offset).astype(float)
    return np.array([0.0, 0.6 + 0.3 * index, 1.0])



class SensorFigure:
    """A reference body and one triad per sensor in a pyvista plotter (the renderer active at build)."""

    def __init__(self, plotter: pv.Plotter, names, prefix: str = "live"):
        self.plotter = plotter
        self.names = tuple(names)
        self.origins = np.array([place_position(n, k) for k, n in enumerate(self.names)]).reshape(-1, 3)
        index = {name: k for k, name in enumerate(JOINTS)}
        body = pv.PolyData(np.array(list(JOINTS.values()), dtype=float))
        body.lines = np.column_stack([np.full(len(BONES), 2), [[index[a], index[b]] for a, b in BONES]]).ravel()
        s = len(self.names)
        self.triads = pv.PolyData()
        self.triads.points = np.repeat(self.origins, 4, axis=0)
        cells = [[2, 4 * k, 4 * k + axis] for k in range(s) for axis in (1, 2, 3)]
        self.triads.lines = np.array(cells, dtype=np.int64).ravel()
        self.triads.cell_data["rgb"] = np.tile(TRIAD_RGB, (s, 1))
        self.actors = [
            plotter.add_mesh(body, color=FIGURE_COLOR, line_width=4, pickable=False, name=f"{prefix}_body",
                             reset_camera=False),
            plotter.add_mesh(self.triads, scalars="rgb", rgb=True, line_width=6, pickable=False,
                             name=f"{prefix}_triads", reset_camera=False),
        ]
        self.updates = 0

    def show(self, quat: np.ndarray) -> None:
        """Rotate the triads to ``quat`` (D, 4), (w, x, y, z) sensor -> global; NaN keeps the last pose."""
        quat = np.asarray(quat, dtype=float).reshape(-1, 4)
        points = np.array(self.triads.points)
        for k in range(min(len(quat), len(self.origins))):
            if not np.isfinite(quat[k]).all():
                continue
            axes = rotations.rotate(np.broadcast_to(quat[k], (3, 4)), np.eye(3) * TRIAD_LENGTH_M)
            points[4 * k + 1:4 * k + 4] = self.origins[k] + axes
        self.triads.points[:] = points
        self.triads.GetPoints().Modified()
        self.updates += 1

    def remove(self) -> None:
        for actor in self.actors:
            self.plotter.remove_actor(actor, render=False)
        self.actors = []
