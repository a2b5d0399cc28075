"""The actors of the 3D view and their per-frame update.

Built once per document (:meth:`BodyScene.build`); afterwards :meth:`BodyScene.show_frame`
only writes into the existing point arrays (``points[:] = xyz``, ``Modified()``).
Missing markers are hidden by leaving them out of the vertex/line connectivity,
which is rewritten only when the set of missing markers changes; actors are never
re-added during playback.

Markers and bones share one ``vtkPoints`` so a frame costs one copy.  Hidden points
are parked at the centroid of the visible ones so the bounds stay finite and tight.

Marker clouds are drawn as screen-sized points and thin lines (dozens of markers,
a few centimetres apart, must each stay visible at any zoom).  A skeleton (ASF/AMC)
has only its joints, so it is drawn as a body: bones as tubes and joints as spheres
sized relative to the body (:data:`BONE_RADIUS`, :data:`JOINT_RADIUS`), through VTK
filters on the same points, so they follow every frame without being rebuilt.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkCommonCore import vtkStringArray
from vtkmodules.vtkCommonDataModel import vtkDataObject
from vtkmodules.vtkFiltersCore import vtkGlyph3D, vtkTubeFilter
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkRenderingCore import vtkActor2D
from vtkmodules.vtkRenderingLabel import vtkLabeledDataMapper

from app.core.resample import valid_runs
from app.core.skeleton import SkeletonMotion
from app.state.document import MotionDocument

MARKER_COLOR = "#3b82c4"
BONE_COLOR = "#9aa4b1"
SELECTED_COLOR = "#ffb000"
# The selected marker's path: the selection colour as 80 % opaque over white would look, but drawn opaque.
# One translucent actor switches VTK's order-independent translucency on (several full-window passes): with
# software GL it doubled the frame while a marker was selected (25.6 -> 12.7 ms, load 3).
TRAJECTORY_COLOR = "#ffc033"
TRIAD_RGB = np.array([[230, 40, 40], [40, 190, 40], [40, 90, 240]], dtype=np.uint8)
JOINT_COLOR = "#2f6db5"
SKELETON_BONE_COLOR = "#94a0ae"  # shaded tubes read darker than this: close to the marker edges' grey
# Radii as fractions of body_size(): ~2.5 cm joints and ~1.5 cm bones on a standing 1.7 m performer, so the
# joints of a hand (wrist, hand, fingers, thumb; 4-6 cm apart in HDM05) stay apart and the bones read as limbs.
JOINT_RADIUS = 0.014
BONE_RADIUS = 0.0085
DEFAULT_BODY_SIZE_M = 1.8  # when no frame has a point


def body_size(points: np.ndarray) -> float:
    """Size of a body in metres: the median over frames of its bounding-box diagonal.

    Parameters
    ----------
    points : (T, N, 3) float, metres, NaN where missing
    """
    seen = np.isfinite(points).all(axis=2).any(axis=1)  # frames with at least one point
    if not seen.any():
        return DEFAULT_BODY_SIZE_M
    lo, hi = np.nanmin(points[seen], axis=1), np.nanmax(points[seen], axis=1)
    diagonal = np.linalg.norm(hi - lo, axis=1)
    diagonal = diagonal[diagonal > 0]
    return float(np.median(diagonal)) if len(diagonal) else DEFAULT_BODY_SIZE_M


def _vertices(indices: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones_like(indices), indices]).ravel()


def _lines(pairs: np.ndarray) -> np.ndarray:
    return np.column_stack([np.full(len(pairs), 2), pairs]).ravel() if len(pairs) else np.empty(0, np.int64)


def fill_missing(xyz: np.ndarray, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) positions with NaN rows replaced by the visible centroid, and the (N,) visible mask."""
    ok = np.isfinite(xyz).all(axis=1)
    if ok.all():
        return xyz, ok
    centre = xyz[ok].mean(axis=0) if ok.any() else fallback
    return np.where(ok[:, None], xyz, centre), ok


class BodyScene:
    """Markers, bones, labels, selection, trajectory and sensor triads of one document."""

    def __init__(self, plotter: pv.Plotter):
        self.plotter = plotter
        self.document: MotionDocument | None = None
        self.visible = np.zeros(0, bool)
        self.triad_visible = np.zeros(0, bool)
        self.actors: dict[str, object] = {}
        self.joints: pv.PolyData | None = None  # skeletons only: the input of the joint spheres
        self._labels = vtkStringArray()
        self.shown = True  # False while a layer covers the body (see set_shown)

    # -- building (once per document) -----------------------------------------------------------
    def build(self, document: MotionDocument) -> None:
        for name in list(self.actors):
            self.plotter.remove_actor(self.actors.pop(name), render=False)
        self.document = document
        self.joints = None
        body = document.body
        if body is not None:
            n = len(body.labels)
            self.markers = pv.PolyData(np.zeros((n, 3)))
            self.bones = pv.PolyData()
            self.bones.SetPoints(self.markers.GetPoints())
            if isinstance(document.motion, SkeletonMotion):
                self._add_skeleton(body_size(body.points))
            else:
                self.actors["markers"] = self.plotter.add_mesh(
                    self.markers, color=MARKER_COLOR, point_size=11, render_points_as_spheres=True,
                    pickable=False, name="markers", reset_camera=False)
                self.actors["bones"] = self.plotter.add_mesh(
                    self.bones, color=BONE_COLOR, line_width=3, pickable=False, name="bones", reset_camera=False)
            self._build_labels(body.labels)
            self.selected = pv.PolyData(np.zeros((1, 3)))
            self.actors["selected"] = self.plotter.add_mesh(
                self.selected, color=SELECTED_COLOR, point_size=18, render_points_as_spheres=True,
                name="selected", reset_camera=False)
            self.trajectory = pv.PolyData(np.zeros((2, 3)), lines=np.array([2, 0, 1]))
            self.actors["trajectory"] = self.plotter.add_mesh(
                self.trajectory, color=TRAJECTORY_COLOR, line_width=2, name="trajectory",
                reset_camera=False)
            self.visible = np.zeros(n, bool)
            self.actors["selected"].SetVisibility(False)
            self.actors["trajectory"].SetVisibility(False)
        if document.triads is not None:
            s = document.triads.shape[1]
            self.triads = pv.PolyData()  # lines only: pv.PolyData(points) would add a vertex per point
            self.triads.points = np.zeros((s * 4, 3))
            self.triad_visible = np.zeros(s, bool)
            self._set_triad_lines(np.ones(s, bool))
            self.actors["triads"] = self.plotter.add_mesh(
                self.triads, scalars="rgb", rgb=True, line_width=5, name="triads", reset_camera=False)
        if not self.shown:
            for actor in self.actors.values():
                self.plotter.renderer.RemoveViewProp(actor)

    def set_shown(self, shown: bool) -> None:
        """Take the document's actors out of the renderer (``False``) or put them back (``True``).

        Their data and visibility go on being updated meanwhile, so nothing needs rebuilding when they
        come back; a document opened while they are out is built out too.
        """
        shown = bool(shown)
        if shown == self.shown:
            return
        self.shown = shown
        renderer = self.plotter.renderer
        for actor in self.actors.values():
            if shown:
                renderer.AddViewProp(actor)
            else:
                renderer.RemoveViewProp(actor)

    def _add_skeleton(self, size: float) -> None:
        """Bones as tubes, joints as spheres, both ``size``-relative and fed by the shared points."""
        tubes = vtkTubeFilter()
        tubes.SetInputData(self.bones)
        tubes.SetRadius(BONE_RADIUS * size)
        tubes.SetNumberOfSides(12)
        self.joints = pv.PolyData()  # the joints without the label strings, which a glyph filter would copy
        self.joints.SetPoints(self.markers.GetPoints())
        self.joints.point_data["shown"] = np.zeros(self.markers.n_points)  # a hidden joint is scaled to nothing
        sphere = vtkSphereSource()
        sphere.SetRadius(JOINT_RADIUS * size)
        sphere.SetThetaResolution(16)
        sphere.SetPhiResolution(10)
        spheres = vtkGlyph3D()
        spheres.SetInputData(self.joints)
        spheres.SetSourceConnection(sphere.GetOutputPort())
        spheres.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_POINTS, "shown")
        spheres.SetScaleModeToScaleByScalar()
        spheres.OrientOff()
        self._filters = (tubes, spheres)  # the actors' mappers hold them too; kept for tests and clarity
        for name, source, colour in (("bones", tubes, SKELETON_BONE_COLOR), ("markers", spheres, JOINT_COLOR)):
            actor = self.plotter.add_mesh(source, color=colour, pickable=False, name=name,
                                          reset_camera=False)
            actor.GetMapper().ScalarVisibilityOff()  # the glyphs carry their scale as scalars: not colours
            self.actors[name] = actor

    def _build_labels(self, labels) -> None:
        self._labels = vtkStringArray()
        self._labels.SetName("label")
        self._labels.SetNumberOfValues(len(labels))
        for i, label in enumerate(labels):
            self._labels.SetValue(i, label)
        self._label_names = tuple(labels)
        self.markers.GetPointData().AddArray(self._labels)
        mapper = vtkLabeledDataMapper()
        mapper.SetInputData(self.markers)
        mapper.SetLabelModeToLabelFieldData()
        mapper.SetFieldDataName("label")
        text = mapper.GetLabelTextProperty()
        text.SetFontSize(12)
        text.SetColor(0.1, 0.1, 0.1)
        text.SetBold(True)
        text.SetShadow(False)
        actor = vtkActor2D()
        actor.SetMapper(mapper)
        actor.SetVisibility(False)
        self.plotter.add_actor(actor, name="labels", reset_camera=False, render=False)
        self.actors["labels"] = actor

    def _set_triad_lines(self, visible: np.ndarray) -> None:
        if np.array_equal(visible, self.triad_visible):
            return
        self.triad_visible = visible.copy()
        actor = self.actors.get("triads")
        if actor is not None:
            actor.SetVisibility(bool(visible.any()))
        if not visible.any():  # VTK refuses an empty colour array; hiding the actor says the same
            return
        sensors = np.flatnonzero(visible)
        pairs = np.array([(4 * s, 4 * s + k) for s in sensors for k in (1, 2, 3)], dtype=np.int64).reshape(-1, 2)
        self.triads.lines = _lines(pairs)
        self.triads.cell_data["rgb"] = np.tile(TRIAD_RGB, (len(sensors), 1))

    # -- per frame -------------------------------------------------------------------------------
    def show_frame(self, frame: int, selection: str = "") -> None:
        """Write frame ``frame`` into the existing datasets (no actor is added or removed)."""
        doc = self.document
        if doc is None:
            return
        if doc.body is not None:
            xyz, ok = fill_missing(doc.body.points[frame], np.zeros(3))
            self.markers.points[:] = xyz
            self.markers.GetPoints().Modified()
            if not np.array_equal(ok, self.visible):
                self._set_visible(ok)
            self._show_selected(frame, selection)
        if doc.triads is not None:
            pts = doc.triads[frame].reshape(-1, 3)
            ok = np.isfinite(doc.triads[frame]).all(axis=(1, 2))
            self.triads.points[:] = np.where(np.isfinite(pts), pts, 0.0)
            self.triads.GetPoints().Modified()
            self._set_triad_lines(ok)

    def _set_visible(self, ok: np.ndarray) -> None:
        self.visible = ok.copy()
        self.markers.verts = _vertices(np.flatnonzero(ok))
        if self.joints is not None:
            self.joints.point_data["shown"][:] = ok
            self.joints.Modified()
        edges = self.document.body.edges
        self.bones.lines = _lines(edges[ok[edges[:, 0]] & ok[edges[:, 1]]]) if len(edges) else np.empty(0, np.int64)
        for i, label in enumerate(self._label_names):  # a missing marker keeps no floating label
            self._labels.SetValue(i, label if ok[i] else "")
        self._labels.Modified()

    def _show_selected(self, frame: int, selection: str) -> None:
        actor = self.actors["selected"]
        if not selection:
            actor.SetVisibility(False)
            return
        xyz = self.document.body.points[frame, self.document.body.labels.index(selection)]
        actor.SetVisibility(bool(np.isfinite(xyz).all()))
        if np.isfinite(xyz).all():
            self.selected.points[0] = xyz
            self.selected.GetPoints().Modified()

    def set_trajectory(self, selection: str, show: bool) -> None:
        """Draw the whole trajectory of the selected marker, broken at its gaps (on selection only)."""
        if self.document is None or self.document.body is None:
            return
        actor = self.actors["trajectory"]
        if not selection or not show:
            actor.SetVisibility(False)
            return
        path = self.document.body.points[:, self.document.body.labels.index(selection)]
        runs = [(a, b) for a, b in valid_runs(np.isfinite(path).all(axis=1)) if b - a >= 2]
        if not runs:
            actor.SetVisibility(False)
            return
        keep = np.concatenate([np.arange(a, b) for a, b in runs])
        cells, start = [], 0
        for a, b in runs:
            cells += [b - a, *range(start, start + b - a)]
            start += b - a
        self.trajectory.points = path[keep]
        self.trajectory.lines = np.array(cells, dtype=np.int64)
        actor.SetVisibility(True)

    def set_labels_visible(self, show: bool) -> None:
        if "labels" in self.actors:
            self.actors["labels"].SetVisibility(bool(show))

    def body_centre(self, frame: int) -> np.ndarray | None:
        """(3,) centroid of the visible body points at ``frame``, metres."""
        if self.document is None or self.document.body is None:
            return None
        xyz = self.document.body.points[frame]
        ok = np.isfinite(xyz).all(axis=1)
        return xyz[ok].mean(axis=0) if ok.any() else None
