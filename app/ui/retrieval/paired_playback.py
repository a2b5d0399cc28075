"""Query and match side by side, played in lockstep along the DTW warping path.

Left the query, right the match, in one plotter with two renderers
(bodies drawn by the main view's :class:`~app.ui.view3d.scene.BodyScene`;
an inertial recording without a body gets triads on the reference pose,
:class:`~app.ui.view3d.sensor_figure.SensorFigure`).  Below, the local cost matrix with
the warping path over it; the cursor on the path is the current step, and a
click on the matrix moves playback to the nearest path cell.  Actors are built
once per pair; a step only rewrites points.

The plotter (an off-screen VTK render window with two renderers, shown as an image,
:mod:`app.ui.view3d.raster_plotter`, so the window stays raster; from its
first show an OpenGL context) is created only when the view is first shown or
given a pair, not with the window; until then its place holds an empty widget.  Each side's camera follows its
body as the main view's does (:class:`~app.ui.view3d.camera.FollowCamera`: the body's reach over a short
window, panned and zoomed, from the direction the user left the camera in); a side without a body frames
the reference pose.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject, Qt, QTimer, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSlider, QSplitter, QVBoxLayout, QWidget

from app.state.retrieval.pairs import PairData
from app.ui.view3d.camera import FollowCamera, frame_points
from app.ui.view3d.interaction import install_app_interaction
from app.ui.view3d.raster_plotter import RasterPlotter
from app.ui.view3d.scene import BodyScene
from app.ui.view3d.sensor_figure import SensorFigure
from app.ui.view3d.view import MULTI_SAMPLES

EMPTY_TITLE = "Select a hit in the retrieval panel to play it beside the query"
VIEW_DIRECTION, VIEW_UP = (1, -1.2, 0.5), (0, 0, 1)  # the main view's "reset" preset
# where SensorFigure draws its reference pose (metres): framed like a body of that size
REFERENCE_POSE_BOX = np.array([[x, y, z] for x in (-0.4, 0.4) for y in (-0.4, 0.4) for z in (0.0, 1.8)])


class _Side:
    """One document in one renderer of the paired view."""

    def __init__(self, plotter, column: int, document, first_frame: int):
        plotter.subplot(0, column)
        self.renderer = plotter.renderer
        self.document = document
        self.scene = self.figure = self.follower = None
        self.frame = first_frame
        body = document.body
        if body is not None:
            self.scene = BodyScene(plotter)
            self.scene.build(document)
            self.follower = FollowCamera(body.points, document.rate, margin=0.04)
        else:
            self.figure = SensorFigure(plotter, document.sensor_names, prefix=f"pair{column}")
        self.plotter, self.column = plotter, column

    def show(self, frame: int) -> None:
        self.frame = frame
        if self.scene is not None:
            self.scene.show_frame(frame)
            self.follower.frame(self.renderer, frame)
        else:
            self.figure.show(np.stack([t.quat[frame] for t in self.document.sensors.sensors]))
        # the interactor resets the clipping range to the current pose when the user turns the camera;
        # a later pose could then fall outside it, so reset it for every pose shown
        self.renderer.ResetCameraClippingRange()

    def fit_camera(self) -> None:
        """Look from the main view's "reset" direction at the body around the frame shown."""
        camera = self.renderer.GetActiveCamera()
        camera.SetFocalPoint(0.0, 0.0, 0.0)
        camera.SetPosition(*VIEW_DIRECTION)
        camera.SetViewUp(*VIEW_UP)
        if self.follower is None or not self.follower.frame(self.renderer, self.frame):
            frame_points(self.renderer, REFERENCE_POSE_BOX, VIEW_DIRECTION, VIEW_UP)

    def refit(self) -> None:
        """Frame again for the renderer's new size, from the camera's current direction."""
        if self.follower is None or not self.follower.frame(self.renderer, self.frame):
            frame_points(self.renderer, REFERENCE_POSE_BOX, VIEW_DIRECTION, VIEW_UP)

    def remove(self) -> None:
        if self.scene is not None:
            for actor in self.scene.actors.values():
                self.plotter.remove_actor(actor, render=False)
            self.scene.actors.clear()
        if self.figure is not None:
            self.figure.remove()


class PairedPlaybackView(QWidget):
    """Paired playback of a :class:`PairData`; ``stepChanged(step)`` as the cursor moves."""

    stepChanged = Signal(int)

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.plotter: RasterPlotter | None = None  # created by ensure_plotter() when first needed
        self.scene_holder = QWidget()
        self.scene_holder.setMinimumWidth(160)
        holder_layout = QVBoxLayout(self.scene_holder)
        holder_layout.setContentsMargins(0, 0, 0, 0)
        self._refit_queued = self._creating = False
        self.cost_plot = pg.PlotWidget(background="w")
        self.cost_plot.setLabel("bottom", "query frame (library rate)")
        self.cost_plot.setLabel("left", "match frame")
        self.cost_plot.setMinimumWidth(150)
        self.cost_image = pg.ImageItem(axisOrder="col-major")
        self.cost_image.setColorMap(pg.colormap.get("viridis"))
        self.cost_plot.addItem(self.cost_image)
        self.path_curve = self.cost_plot.plot([], [], pen=pg.mkPen("#ff3030", width=2))
        self.cursor = pg.ScatterPlotItem(size=12, brush=pg.mkBrush("#ffffff"), pen=pg.mkPen("#000", width=2))
        self.cost_plot.addItem(self.cursor)
        self.cost_plot.scene().sigMouseClicked.connect(self._on_cost_clicked)
        self.title = QLabel(EMPTY_TITLE)
        self.title.setWordWrap(True)
        self.play_button = QPushButton("▶ Play")
        self.play_button.clicked.connect(self.toggle_play)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.valueChanged.connect(self.set_step)
        self.readout = QLabel("")
        controls = QHBoxLayout()
        controls.addWidget(self.play_button)
        controls.addWidget(self.slider, 1)
        controls.addWidget(self.readout)
        split = QSplitter(Qt.Orientation.Horizontal)
        split.addWidget(self.scene_holder)
        split.addWidget(self.cost_plot)
        split.setSizes([700, 300])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.title)
        layout.addWidget(split, 1)
        layout.addLayout(controls)
        self.timer = QTimer(self)
        self.timer.timeout.connect(self._on_timer)
        self.pair: PairData | None = None
        self.step = 0
        self._sides: list[_Side] = []
        self.setMinimumHeight(300)

    # -- the 3D views, created on demand ----------------------------------------------------------
    def ensure_plotter(self) -> RasterPlotter | None:
        """The two-renderer plotter, created on the first call (None while being created)."""
        if self.plotter is None and not self._creating:
            # The first OpenGL widget of a top-level window (a floating dock, the view on its own) makes Qt
            # re-create that window, which shows this view again: showEvent must not create a second one.
            self._creating = True
            try:
                plotter = RasterPlotter(self.scene_holder, multi_samples=MULTI_SAMPLES, shape=(1, 2))
            finally:
                self._creating = False
            plotter.interactor.setAcceptDrops(False)
            self._style = install_app_interaction(plotter)  # VTK's own keys off, as in the main view
            for column in (0, 1):
                plotter.subplot(0, column)
                plotter.set_background("white", top="#dde6ef")
            plotter.interactor.installEventFilter(self)
            self.scene_holder.layout().addWidget(plotter.interactor)
            self.plotter = plotter
        return self.plotter

    def showEvent(self, event) -> None:  # noqa: N802 - Qt override
        super().showEvent(event)
        self.ensure_plotter()

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        # A pair given while the view was hidden, or a dock dragged larger, was framed for another size.
        # Refit once the interactor has passed its new size on to VTK (it does so in its own resizeEvent,
        # after this filter), so on the next turn of the event loop.
        if event.type() == QEvent.Type.Resize and self._sides and not self._refit_queued:
            self._refit_queued = True
            QTimer.singleShot(0, self, self._refit)  # dropped if the view is gone by then
        return False

    def _refit(self) -> None:
        self._refit_queued = False
        if self.plotter is not None and self._sides:
            for side in self._sides:
                side.refit()
            self.plotter.render()

    # -- pair -----------------------------------------------------------------------------------
    def show_pair(self, pair: PairData, play: bool = True) -> None:
        """Build the two sides for ``pair`` and start playing from the first path cell."""
        plotter = self.ensure_plotter()
        self.pause()
        for side in self._sides:
            side.remove()
        self.pair = pair
        first = pair.frames_at(0)
        self._sides = [_Side(plotter, 0, pair.query_document, first[0]),
                       _Side(plotter, 1, pair.match_document, first[1])]
        for side in self._sides:
            side.fit_camera()
        self.title.setText(f"{pair.query_label}   ↔   {pair.match_label}")
        cost = pair.alignment.cost
        self.cost_image.setImage(cost, autoLevels=True)
        path = pair.alignment.path
        self.path_curve.setData(path[:, 0] + 0.5, path[:, 1] + 0.5)
        # this pair's matrix, whatever the last one's range or the user's zoom: autoRange() on a hidden view
        # (a pair given while another tab is in front) kept the previous pair's axes
        self.cost_plot.getViewBox().setRange(xRange=(0, cost.shape[0]), yRange=(0, cost.shape[1]), padding=0)
        self.slider.blockSignals(True)
        self.slider.setRange(0, pair.steps - 1)
        self.slider.blockSignals(False)
        self.timer.setInterval(round(1000 / pair.alignment.rate))
        self.step = -1
        self.set_step(0)
        if play:
            self.play()

    def clear(self, title: str = "") -> None:
        """Show no pair (a new result came: the last pair belonged to the one before), with ``title``."""
        self.pause()
        for side in self._sides:
            side.remove()
        self._sides = []
        self.pair = None
        self.step = -1
        self.title.setText(title or EMPTY_TITLE)
        self.cost_image.clear()
        self.path_curve.setData([], [])
        self.cursor.setData([], [])
        self.slider.blockSignals(True)
        self.slider.setRange(0, 0)
        self.slider.blockSignals(False)
        self.readout.setText("")
        if self.plotter is not None:
            self.plotter.render()

    def set_step(self, step: int) -> None:
        """Show path cell ``step``: both bodies at their aligned frames, the cursor on the path."""
        if self.pair is None:
            return
        step = int(np.clip(step, 0, self.pair.steps - 1))
        if step == self.step:
            return
        self.step = step
        qf, mf = self.pair.frames_at(step)
        for side, frame in zip(self._sides, (qf, mf)):
            side.show(frame)
        i, j = self.pair.alignment.path[step]
        self.cursor.setData([i + 0.5], [j + 0.5])
        self.slider.blockSignals(True)
        self.slider.setValue(step)
        self.slider.blockSignals(False)
        self.readout.setText(f"query frame {qf} ↔ match frame {mf}")
        self.plotter.render()
        self.stepChanged.emit(step)

    @property
    def frames(self) -> tuple[int, int]:
        return self.pair.frames_at(self.step) if self.pair else (0, 0)

    # -- playback -------------------------------------------------------------------------------
    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def play(self) -> None:
        if self.pair is not None:
            if self.step >= self.pair.steps - 1:
                self.set_step(0)
            self.timer.start()
            self.play_button.setText("❚❚ Pause")

    def pause(self) -> None:
        self.timer.stop()
        self.play_button.setText("▶ Play")

    def toggle_play(self) -> None:
        self.pause() if self.playing else self.play()

    def _on_timer(self) -> None:
        if self.pair is None or self.step >= self.pair.steps - 1:
            self.pause()
            return
        self.set_step(self.step + 1)

    def _on_cost_clicked(self, event) -> None:
        if self.pair is None:
            return
        point = self.cost_plot.getViewBox().mapSceneToView(event.scenePos())
        self.set_step(self.pair.step_near(point.x() - 0.5, point.y() - 0.5))

    def shutdown(self) -> None:
        self.pause()
        if self.plotter is not None:
            self.plotter.close()
