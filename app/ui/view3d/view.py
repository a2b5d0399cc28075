"""The 3D view: a pyvista plotter driven by the session, shown as an image in a raster widget.

VTK renders off screen and the widget paints the image
(:mod:`app.ui.view3d.raster_plotter`): a ``QOpenGLWidget`` would make the whole
window OpenGL-composited, and with software OpenGL every repaint of the window
then cost more than the 3D render itself.  Each session change asks for a render,
done at the view's next paint: the session (and the playback clock behind it)
sets the pace, and changes between two paints cost one render.  Click a marker to
select it; hover a sensor triad to see its name; camera presets front, side,
top and reset; the camera follows the body (View ▸ Follow, on by default).
VTK's own keys are off (:mod:`app.ui.view3d.interaction`).
"""

from __future__ import annotations

import os

import numpy as np
import pyvista as pv
from PySide6.QtCore import QEvent, QObject, QPoint
from PySide6.QtWidgets import QToolTip, QVBoxLayout, QWidget

from app.ui.session import Session
from app.ui.view3d.camera import FollowCamera
from app.ui.view3d.floor import floor_grid
from app.ui.view3d.interaction import install_app_interaction
from app.ui.view3d.layer_host import LayerStack
from app.ui.view3d.layers import SceneLayer
from app.ui.view3d.picking import nearest_segment_within, nearest_within, project_to_display, qt_to_display
from app.ui.view3d.raster_plotter import RasterPlotter
from app.ui.view3d.scene import BodyScene

# MSAA costs ~4x fill rate; with software OpenGL (llvmpipe under Xvfb, remote desktops) it halved the
# frame rate (benchmarks/bench_playback.py), so it is off unless XMODAL_MSAA asks for it.
MULTI_SAMPLES = int(os.environ.get("XMODAL_MSAA", "0"))
CLICK_SLOP_PX = 4  # a press and release closer than this is a click, not a camera drag
# Camera direction (from the focal point towards the camera) and view-up of each preset; the performer
# starts facing +X in HDM05 and the demo, so "front" looks at them from +X.
# Front and side look slightly down so the floor grid reads as a floor, not as a line.
PRESETS = {"front": ((1, 0, 0.2), (0, 0, 1)), "side": ((0, -1, 0.2), (0, 0, 1)), "top": ((0, 0, 1), (1, 0, 0)),
           "reset": ((1, -1.2, 0.5), (0, 0, 1))}
FRAME_MARGIN = 0.12  # of the view, around the body at the current frame: room to move before it leaves


class View3D(QWidget):
    """3D view of the session's document (markers, bones, triads, selection)."""

    def __init__(self, session: Session, parent: QWidget | None = None):
        super().__init__(parent)
        self.session = session
        self.plotter = RasterPlotter(self, multi_samples=MULTI_SAMPLES)
        self.plotter.interactor.setAcceptDrops(False)  # drops go to the main window, which opens files
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.plotter.interactor)
        self.plotter.set_background("white", top="#dde6ef")
        self.plotter.add_axes(interactive=False, line_width=3)
        self.style = install_app_interaction(self.plotter)  # no VTK key acts behind the menus' back
        self.scene = BodyScene(self.plotter)
        self._static: list = []  # the floor and the world axes
        self._floor_key: tuple | None = None  # (size, centre) of the floor drawn
        self._floor_mesh = None
        self._press: QPoint | None = None
        self._follower: FollowCamera | None = None  # the body's points of the document shown
        self._clip_bounds: tuple | None = None  # see _scene_bounds
        self.layers = LayerStack(self.plotter, self.scene, self._static, self._on_uncovered, self._on_layers_changed)
        self.plotter.interactor.installEventFilter(self)
        session.motionChanged.connect(self._on_session_motion)
        session.frameChanged.connect(self._on_session_frame)
        session.selectionChanged.connect(self._on_session_selection)
        session.optionChanged.connect(self._on_session_option)

    # -- session -> view ------------------------------------------------------------------------
    def _on_session_motion(self) -> None:
        doc = self.session.document
        self._clip_bounds = None
        if doc is None:
            self.layers.show_sensor_frames(None, 0)
            for actor in self._static:
                self.plotter.remove_actor(actor, render=False)
            self._static.clear()  # in place: the layer stack holds this list
            self._floor_key = None
            return
        self.scene.build(doc)
        self._follower = FollowCamera(doc.body.points, doc.rate, FRAME_MARGIN) if doc.body is not None else None
        self.layers.show_sensor_frames(doc, self.session.frame)
        self._add_floor_and_axes()
        self.scene.set_labels_visible(self.session.options["labels"])
        self.scene.show_frame(self.session.frame, self.session.selection)
        if self.layers.covering() is None:
            self.camera_preset("reset")
        else:  # a layer covers the body (e.g. the live figure): it keeps the view
            self.layers.apply()

    def _add_floor_and_axes(self) -> None:
        """A 0.5 m grid under the body and the world axes: created once, the grid's mesh refitted in place
        when a document needs another floor (re-adding the actors cost ~40-50 ms per opened file)."""
        doc = self.session.document
        if doc.body is not None and np.isfinite(doc.body.points).any():
            lo = np.nanmin(doc.body.points.reshape(-1, 3), axis=0)
            hi = np.nanmax(doc.body.points.reshape(-1, 3), axis=0)
        else:
            lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 0.0])
        size = float(np.ceil(max(hi[0] - lo[0], hi[1] - lo[1], 2.0) + 2.0))
        centre = (float(np.round((lo[0] + hi[0]) / 2)), float(np.round((lo[1] + hi[1]) / 2)), 0.0)
        if self._floor_key == (size, centre):
            return
        self._floor_key = (size, centre)
        floor = floor_grid(size, centre)  # 0.5 m squares
        if self._static:
            self._floor_mesh.copy_from(floor)
            return
        self._floor_mesh = floor
        self._static.append(self.plotter.add_mesh(floor, color="#b8c0c8", line_width=1,
                                                  pickable=False, reset_camera=False, name="floor"))
        for axis, colour in enumerate(("#e02828", "#28be28", "#2850f0")):
            end = np.zeros(3)
            end[axis] = 0.5
            self._static.append(self.plotter.add_mesh(pv.Line((0, 0, 0), end), color=colour, line_width=4,
                                                      pickable=False, reset_camera=False, name=f"world{axis}"))
        if self.layers.covering() is not None:
            for actor in self._static:
                self.plotter.renderer.RemoveViewProp(actor)

    def _on_session_frame(self, frame: int) -> None:
        self.scene.show_frame(frame, self.session.selection)
        self.layers.show_frame(frame)
        if self.session.options["follow"] and self.scene.shown:
            self._follow(frame)
        self.render()

    def _on_session_selection(self, label: str) -> None:
        self.scene.set_trajectory(label, self.session.options["trajectory"])
        self.scene.show_frame(self.session.frame, label)
        self.render()

    def _on_session_option(self, name: str, value) -> None:
        if name == "labels":
            self.scene.set_labels_visible(value)
        elif name == "trajectory":
            self.scene.set_trajectory(self.session.selection, value)
        elif name == "follow":
            if value:
                self._follow(self.session.frame)
        else:
            return
        self.render()

    # -- layers (app.ui.view3d.layer_host) -------------------------------------------------------
    def add_layer(self, name: str, layer: SceneLayer) -> SceneLayer:
        """Show ``layer`` under ``name`` (replacing a layer of that name); returns it."""
        return self.layers.add(name, layer)

    def remove_layer(self, name: str, render: bool = True) -> None:
        """Remove layer ``name`` (no-op if absent); a body it covered comes back, framed."""
        self.layers.remove(name, render)

    def _on_uncovered(self) -> None:
        if self.session.document is not None:
            self.camera_preset("reset")

    def _on_layers_changed(self, camera_moved: bool) -> None:
        self._clip_bounds = None  # other actors are drawn: the follow camera's clipping bounds change
        self.render()

    def render(self) -> None:
        """Show the scene's changes: rendered at the view's next paint, once for all changes before it."""
        self.plotter.interactor.request_render()

    @property
    def renders(self) -> int:
        """Renders of the 3D view so far."""
        return self.plotter.interactor.frames

    # -- camera ---------------------------------------------------------------------------------
    def camera_preset(self, name: str) -> None:
        """Look at the body from ``name`` in :data:`PRESETS` and fit it in the view (its reach over the
        follow window around the current frame, so following from here does not jump)."""
        direction, up = PRESETS[name]
        self.plotter.view_vector(direction, viewup=up)
        if self._follower is None or not self._follower.frame(self.plotter.renderer, self.session.frame,
                                                              reset_zoom=True):
            self.plotter.reset_camera()
        self.plotter.renderer.ResetCameraClippingRange()  # the floor and the axes too, not only the body
        self.render()

    def _follow(self, frame: int) -> None:
        """Pan and zoom to the body's reach around ``frame`` (:class:`FollowCamera`), from the camera's
        current direction; the clipping range from the cached scene bounds (cheaper than VTK's walk)."""
        if self._follower is not None and self.layers.covering() is None \
                and self._follower.frame(self.plotter.renderer, frame):
            self.plotter.renderer.ResetCameraClippingRange(self._scene_bounds())

    def _scene_bounds(self) -> tuple:
        """(xmin, xmax, ymin, ymax, zmin, zmax), metres: what is drawn now and the body over the whole take.

        Given to the clipping-range reset while the camera follows: VTK's own reset walks every actor's
        bounds, which cost ~2-4 ms a frame here.  Computed once per document and layer change; the take's
        extent (with room for the triads and marker sizes) covers every frame the camera will follow to.
        """
        if self._clip_bounds is None:
            bounds = np.array(self.plotter.renderer.ComputeVisiblePropBounds(), float).reshape(3, 2)
            xyz = self.session.document.body.points.reshape(-1, 3)
            if np.isfinite(xyz).any():
                bounds[:, 0] = np.fmin(bounds[:, 0], np.nanmin(xyz, axis=0) - 0.5)
                bounds[:, 1] = np.fmax(bounds[:, 1], np.nanmax(xyz, axis=0) + 0.5)
            self._clip_bounds = tuple(bounds.ravel())
        return self._clip_bounds

    def camera_state(self) -> dict:
        """Camera position, focal point and view-up (metres), JSON-ready."""
        camera = self.plotter.camera
        return {"position": list(camera.position), "focal_point": list(camera.focal_point),
                "up": list(camera.up)}

    def set_camera_state(self, state: dict) -> None:
        """Restore :meth:`camera_state`; malformed entries are ignored."""
        try:
            position, focal, up = (tuple(float(v) for v in state[k]) for k in ("position", "focal_point", "up"))
        except (KeyError, TypeError, ValueError):
            return
        camera = self.plotter.camera
        camera.position, camera.focal_point, camera.up = position, focal, up
        if self._follower is not None:
            self._follower.forget_camera()  # a restored distance is not a zoom of the user's
        self.render()

    # -- picking --------------------------------------------------------------------------------
    def marker_at(self, x: float, y: float) -> str:
        """Label of the visible marker under Qt widget position ``(x, y)``, or "".

        Off every marker, a click on a bone selects the bone's end nearer to the click (for a skeleton,
        the joint that bone moves), so thin bones of a marker cloud or a skeleton are clickable too.
        """
        doc = self.session.document
        if doc is None or doc.body is None or not self.scene.shown:
            return ""
        xyz = np.array(doc.body.points[self.session.frame])
        xy = project_to_display(self.plotter.renderer, xyz)
        display = qt_to_display(self.plotter.interactor, x, y)
        hit = nearest_within(xy, *display)
        if hit is None:
            bone = nearest_segment_within(xy, doc.body.edges, *display)
            if bone is not None:
                edge, t = bone
                hit = int(doc.body.edges[edge][1 if t >= 0.5 else 0])
        return doc.body.labels[hit] if hit is not None else ""

    def sensor_at(self, x: float, y: float) -> str:
        """Name of the sensor whose triad (origin or axis tip) is under ``(x, y)``, or ""."""
        doc = self.session.document
        if doc is None or doc.triads is None:
            return ""
        pts = doc.triads[self.session.frame].reshape(-1, 3)
        hit = nearest_within(project_to_display(self.plotter.renderer, pts),
                             *qt_to_display(self.plotter.interactor, x, y))
        return doc.sensor_names[hit // 4] if hit is not None else ""

    def display_position(self, label: str) -> QPoint:
        """Qt widget position of marker ``label`` at the current frame (for tests and tooltips)."""
        doc = self.session.document
        xyz = doc.body.points[self.session.frame, doc.body.labels.index(label)]
        x, y = project_to_display(self.plotter.renderer, xyz[None])[0]
        ratio = self.plotter.interactor.devicePixelRatioF()
        return QPoint(round(x / ratio), round(self.plotter.interactor.height() - y / ratio))

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        kind = event.type()
        if kind == QEvent.Type.MouseButtonPress:
            self._press = event.position().toPoint()
        elif kind == QEvent.Type.MouseButtonRelease and self._press is not None:
            pos = event.position().toPoint()
            if (pos - self._press).manhattanLength() <= CLICK_SLOP_PX:
                self.session.set_selection(self.marker_at(pos.x(), pos.y()))
            self._press = None
        elif kind == QEvent.Type.MouseMove and not event.buttons():
            pos = event.position().toPoint()
            name = self.sensor_at(pos.x(), pos.y())
            if name:
                QToolTip.showText(event.globalPosition().toPoint(), name.replace("_", " "), self)
            else:
                QToolTip.hideText()
        return False  # the interactor still rotates and zooms

    def shutdown(self) -> None:
        """Release the render window (call before the widget is destroyed)."""
        self.plotter.close()
