"""The 3D view's backdrop: a vertical gradient painted by the widget behind VTK's transparent render.

VTK's own gradient is a full-screen shading pass per render (~20 of ~45 ms per render with llvmpipe at
700x900, load 5); this image is drawn once per size and colour and then only copied
(:mod:`app.ui.view3d.raster_plotter`).
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QImage, QLinearGradient, QPainter


class Backdrop:
    """A cached gradient image from ``top`` to ``bottom`` (``#rrggbb``)."""

    def __init__(self, bottom: str = "#ffffff", top: str = "#ffffff"):
        self.colours = (bottom, top)
        self._image: QImage | None = None

    def set_colours(self, bottom: str, top: str) -> None:
        self.colours, self._image = (bottom, top), None

    def image(self, width: int, height: int, ratio: float) -> QImage:
        """The gradient at ``width`` x ``height`` device pixels (drawn again only when the size changed)."""
        if self._image is None or (self._image.width(), self._image.height()) != (width, height):
            image = QImage(width, height, QImage.Format.Format_RGB32)
            gradient = QLinearGradient(0, 0, 0, height)
            gradient.setColorAt(0.0, QColor(self.colours[1]))
            gradient.setColorAt(1.0, QColor(self.colours[0]))
            painter = QPainter(image)
            painter.fillRect(image.rect(), gradient)
            painter.end()
            image.setDevicePixelRatio(ratio)
            self._image = image
        return self._image
