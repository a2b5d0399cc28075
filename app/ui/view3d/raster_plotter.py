"""A pyvista plotter that renders off screen and shows its image in a plain (raster) Qt widget.

Why not pyvistaqt's ``QtInteractor``: it is a ``QOpenGLWidget``, and a single
``QOpenGLWidget`` switches its whole top-level window to OpenGL composition.  Every
repaint of anything in the window (a plot cursor, the frame read-out) then redraws
and swaps the full window through OpenGL.  With software OpenGL (llvmpipe under
Xvfb or a remote desktop) that cost ~75-110 ms per repaint at 1600x1000, whatever
changed (``benchmarks/bench_playback.py``, docs/performance.md), against ~3-10 ms for
a raster window.  Here VTK renders into its own off-screen framebuffer; after each
render (``EndEvent``, whoever asked for it: the view, a camera drag, a screenshot)
the pixels are read back into a ``QImage`` (~1 ms for 700x900 pixels) and the
widget repaints that image like any other widget, so the window stays raster and
flushes only what changed.

The background gradient is painted by the widget (:mod:`app.ui.view3d.backdrop`), not
by VTK: VTK clears to transparent black and the frame (premultiplied RGBA) is drawn
over it.  :meth:`RasterPlotter.screenshot` returns what the widget shows, gradient included.

:meth:`RasterView.request_render` asks for a render soon instead of now
(:mod:`app.ui.view3d.render_pacer`: one render per burst of changes, at most one per
screen refresh, in its own timer event and never inside the window's repaint, which only
copies the last image); a hidden view does not render at all.  ``plotter.render()``
still renders at once, for whoever needs the pixels now (screenshots).

Mouse events are handed to VTK's interactor (``vtkGenericRenderWindowInteractor``)
as pyvistaqt does, so interactor styles turn and zoom the camera as before.  Keys
are not forwarded at all: the window's shortcuts own them
(:mod:`app.ui.view3d.interaction`).
"""

from __future__ import annotations

import os

import numpy as np
import pyvista as pv
from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QImage, QMouseEvent, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget
from vtkmodules.vtkCommonCore import vtkUnsignedCharArray
from vtkmodules.util.numpy_support import vtk_to_numpy

from app.ui.view3d.backdrop import Backdrop
from app.ui.view3d.render_pacer import RenderPacer

_PRESS = {Qt.MouseButton.LeftButton: "LeftButtonPressEvent", Qt.MouseButton.RightButton: "RightButtonPressEvent",
          Qt.MouseButton.MiddleButton: "MiddleButtonPressEvent"}
_RELEASE = {button: name.replace("Press", "Release") for button, name in _PRESS.items()}


class RasterPlotter(pv.Plotter):
    """A ``pv.Plotter`` rendering off screen for :class:`RasterView`, which is its ``interactor``.

    Parameters
    ----------
    parent : QWidget or None
        Parent of the display widget.
    multi_samples : int
        MSAA samples of the off-screen framebuffer (0: none).
    """

    interactor = None  # the RasterView showing the renders (declared here: pyvista freezes new attributes)

    def __init__(self, parent: QWidget | None = None, multi_samples: int = 0, **kwargs):
        # Inside a running Qt GUI plotting is possible: skip pyvista's probe (a throw-away OpenGL context,
        # ~200 ms at start-up on this machine).  ALLOW_PLOTTING is pyvista's documented switch for it.
        os.environ.setdefault("ALLOW_PLOTTING", "true")
        super().__init__(off_screen=True, **kwargs)  # kwargs: pv.Plotter's, e.g. shape=(1, 2)
        self.render_window.SetMultiSamples(multi_samples)
        self.render_window.SetAlphaBitPlanes(1)  # the frame keeps its alpha: the backdrop shows through
        # No copy into a display buffer nobody shows: the pixels are read from the render buffer itself
        # (14 -> 9.5 ms per render with llvmpipe at 700x900, load 5.6).
        self.render_window.SetSwapBuffers(0)
        self._first_time = False  # render() is a no-op until show(), which an embedded plotter never calls
        self.iren.initialize()
        self.interactor = RasterView(self, parent)
        self._frame_observer = self.render_window.AddObserver("EndEvent", self.interactor.grab_frame)

    def set_background(self, color=None, top=None, **_ignored) -> None:
        """Backdrop of the view: ``color`` at the bottom, fading to ``top`` (any pyvista colour).

        The widget paints it; every renderer clears to transparent black instead.
        """
        for renderer in self.renderers:
            renderer.GradientBackgroundOff()
            renderer.SetBackground(0.0, 0.0, 0.0)
            renderer.SetBackgroundAlpha(0.0)
        if self.interactor is not None:  # pyvista sets its theme's background before the widget exists
            bottom = pv.Color(color if color is not None else "white").hex_rgb
            self.interactor.set_backdrop(bottom, pv.Color(top).hex_rgb if top is not None else bottom)

    def screenshot(self, filename=None, transparent_background=None, return_img=True, window_size=None,
                   scale=None) -> np.ndarray | None:
        """The view as shown, (H, W, 3) uint8 RGB at device pixels ((H, W, 4) RGBA if
        ``transparent_background``: the render without the backdrop); saved to ``filename`` if given."""
        if window_size is not None or scale is not None:
            raise ValueError("RasterPlotter.screenshot renders at the widget's size (no window_size or scale)")
        self.render()
        image = self.interactor.composed(backdrop=not transparent_background)
        if filename:
            image.save(str(filename))
        if not return_img:
            return None
        image = image.convertToFormat(QImage.Format.Format_RGBA8888 if transparent_background
                                      else QImage.Format.Format_RGB888)
        channels = 4 if transparent_background else 3
        rows = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), image.bytesPerLine())
        return rows[:, :image.width() * channels].reshape(image.height(), image.width(), channels).copy()

    def close(self) -> None:
        """Release the render window; the widget keeps its last image."""
        if self.render_window is not None:
            self.render_window.RemoveObserver(self._frame_observer)
        super().close()


class RasterView(QWidget):
    """Shows the renders of a :class:`RasterPlotter` and passes mouse events to its VTK interactor.

    ``frames`` counts the renders read back (one per render of the plotter).
    """

    def __init__(self, plotter: RasterPlotter, parent: QWidget | None = None):
        super().__init__(parent)
        self._plotter = plotter
        self._image: QImage | None = None
        self._pixels = np.zeros((0, 0, 4), np.uint8)  # (H, W, 4) RGBA, top row first
        self._readback = vtkUnsignedCharArray()
        self._wheel = 0
        self._backdrop = Backdrop()
        self._stale = True  # the scene changed since the last render
        self._painting = False
        self.frames = 0
        self.pacer = RenderPacer(self._render_stale, parent=self)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)  # the image covers every pixel
        self.setFocusPolicy(Qt.FocusPolicy.WheelFocus)
        self.setMouseTracking(True)  # hover: the view's tooltips over sensor triads
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumSize(64, 64)

    # -- the image --------------------------------------------------------------------------------
    def device_size(self) -> tuple[int, int]:
        """(width, height) of the widget in device pixels: the size VTK renders at."""
        ratio = self.devicePixelRatioF()
        return max(1, round(self.width() * ratio)), max(1, round(self.height() * ratio))

    def grab_frame(self, *_args) -> None:
        """Read the finished render back into the widget's image and schedule a repaint."""
        window = self._plotter.render_window
        if window is None:
            return
        width, height = window.GetSize()
        # The render framebuffer (front=0) holds the frame just drawn; rows come bottom-up.
        window.GetRGBACharPixelData(0, 0, width - 1, height - 1, 0, self._readback)
        rgba = vtk_to_numpy(self._readback).reshape(height, width, 4)
        if self._pixels.shape != rgba.shape:
            self._pixels = np.empty_like(rgba)
        np.copyto(self._pixels, rgba[::-1])
        image = QImage(self._pixels.data, width, height, 4 * width, QImage.Format.Format_RGBA8888_Premultiplied)
        # Qt blends its own byte order (ARGB32) on SIMD paths; converting once here beats converting per paint.
        image = image.convertToFormat(QImage.Format.Format_ARGB32_Premultiplied)
        image.setDevicePixelRatio(self.devicePixelRatioF())
        self._image = image
        self._stale = False
        self.frames += 1
        self.pacer.rendered()
        if not self._painting:  # rendered outside a paint (a camera drag, a screenshot): show it
            self.update()

    @property
    def render_pending(self) -> bool:
        """True from :meth:`request_render` until the render it asked for is done."""
        return self._stale

    def request_render(self) -> None:
        """Render soon (once, whatever else is requested before it; :class:`RenderPacer`)."""
        self._stale = True
        self.pacer.request()

    def _render_stale(self) -> None:
        if self._stale and self.isVisible() and self._plotter.render_window is not None:
            self._fit_render_window()
            self._plotter.render()  # grab_frame() fills self._image and asks for a repaint

    def set_backdrop(self, bottom: str, top: str) -> None:
        """Colours (``#rrggbb``) of the vertical gradient behind the render."""
        self._backdrop.set_colours(bottom, top)
        self.update()

    def _backdrop_image(self) -> QImage:
        return self._backdrop.image(*self.device_size(), self.devicePixelRatioF())

    def composed(self, backdrop: bool = True) -> QImage:
        """The last render over the backdrop (or over transparency), device pixels."""
        width, height = self.device_size()
        image = QImage(width, height, QImage.Format.Format_ARGB32_Premultiplied)
        image.fill(0)
        painter = QPainter(image)
        layers = ([self._backdrop_image()] if backdrop else []) + ([self._image] if self._image is not None else [])
        for layer in layers:
            layer = layer.copy()
            layer.setDevicePixelRatio(1.0)  # device pixels onto device pixels, whatever the screen's ratio
            painter.drawImage(0, 0, layer)
        painter.end()
        return image

    def _fit_render_window(self) -> bool:
        """Give the render window the widget's device size; True if it changed."""
        window = self._plotter.render_window
        size = self.device_size()
        if window is None or tuple(window.GetSize()) == size:
            return False
        iren = self._plotter.iren.interactor
        iren.UpdateSize(*size)  # resizes the render window too
        iren.InvokeEvent("ConfigureEvent")
        window.SetDPI(round(72 * self.devicePixelRatioF()))
        return True

    def resizeEvent(self, event) -> None:  # noqa: N802 - Qt override
        super().resizeEvent(event)
        self._fit_render_window()
        self.update()  # paintEvent renders at the new size

    def paintEvent(self, _event) -> None:  # noqa: N802 - Qt override
        unfit = self._image is None or (self._image.width(), self._image.height()) != self.device_size()
        if self._stale and not unfit:
            self.pacer.request()  # shown again after a change while hidden: rendered soon, the last image now
        elif unfit and self._plotter.render_window is not None:  # nothing of this size to show: render now
            self._fit_render_window()
            self._painting = True
            try:
                self._plotter.render()  # grab_frame() fills self._image
            finally:
                self._painting = False
        painter = QPainter(self)
        painter.drawImage(0, 0, self._backdrop_image())
        if self._image is not None:
            painter.drawImage(0, 0, self._image)
        painter.end()

    def image(self) -> QImage | None:
        """The last render as shown (device pixels), or None before the first."""
        return self._image

    # -- mouse -> VTK -----------------------------------------------------------------------------
    def _event_info(self, x: float, y: float, modifiers) -> object:
        """Hand VTK the event position (device pixels, y up) and modifiers; returns the interactor."""
        iren = self._plotter.iren.interactor
        ratio = self.devicePixelRatioF()
        ctrl = bool(modifiers & Qt.KeyboardModifier.ControlModifier)
        shift = bool(modifiers & Qt.KeyboardModifier.ShiftModifier)
        iren.SetEventInformation(round(x * ratio), round((self.height() - y - 1) * ratio), ctrl, shift,
                                 chr(0), 0, None)
        return iren

    def _mouse(self, event: QMouseEvent, names: dict) -> None:
        name = names.get(event.button())
        if name is not None and self._plotter.render_window is not None:
            pos = event.position()
            iren = self._event_info(pos.x(), pos.y(), event.modifiers())
            if event.type() == QEvent.Type.MouseButtonDblClick:
                iren.SetRepeatCount(1)
            getattr(iren, name)()

    def mousePressEvent(self, event: QMouseEvent) -> None:  # noqa: N802 - Qt override
        self._mouse(event, _PRESS)

    def mouseDoubleClickEvent(self, event: QMouseEvent) -> None:  # noqa: N802 - Qt override
        self._mouse(event, _PRESS)

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:  # noqa: N802 - Qt override
        self._mouse(event, _RELEASE)

    def mouseMoveEvent(self, event: QMouseEvent) -> None:  # noqa: N802 - Qt override
        if self._plotter.render_window is not None:
            pos = event.position()
            self._event_info(pos.x(), pos.y(), event.modifiers()).MouseMoveEvent()

    def wheelEvent(self, event) -> None:  # noqa: N802 - Qt override
        if self._plotter.render_window is None:
            return
        self._wheel += event.angleDelta().y()
        pos = event.position()
        iren = self._event_info(pos.x(), pos.y(), event.modifiers())
        if self._wheel >= 120:
            iren.MouseWheelForwardEvent()
            self._wheel = 0
        elif self._wheel <= -120:
            iren.MouseWheelBackwardEvent()
            self._wheel = 0

    def enterEvent(self, _event) -> None:  # noqa: N802 - Qt override
        if self._plotter.render_window is not None:
            self._plotter.iren.interactor.EnterEvent()

    def leaveEvent(self, _event) -> None:  # noqa: N802 - Qt override
        if self._plotter.render_window is not None:
            self._plotter.iren.interactor.LeaveEvent()
