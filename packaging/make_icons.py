"""Render resources/icons/xmodal.svg to the PNG sizes desktops use and a multi-size Windows ICO.

Run after editing the SVG: ``python packaging/make_icons.py`` (QtSvg renders, Pillow writes the ICO);
the outputs are checked in so that neither a build nor an install needs to render anything.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

ICONS = Path(__file__).resolve().parent.parent / "resources" / "icons"
SIZES = (16, 24, 32, 48, 64, 128, 256)


def render(svg: Path, size: int) -> bytes:
    from PySide6.QtCore import QBuffer, QByteArray, QIODevice
    from PySide6.QtGui import QImage, QPainter
    from PySide6.QtSvg import QSvgRenderer

    image = QImage(size, size, QImage.Format.Format_ARGB32)
    image.fill(0)
    painter = QPainter(image)
    painter.setRenderHint(QPainter.RenderHint.Antialiasing)
    QSvgRenderer(str(svg)).render(painter)
    painter.end()
    data = QByteArray()
    buffer = QBuffer(data)
    buffer.open(QIODevice.OpenModeFlag.WriteOnly)
    image.save(buffer, "PNG")
    return bytes(data)


def main() -> int:
    from PIL import Image
    from PySide6.QtGui import QGuiApplication

    app = QGuiApplication.instance() or QGuiApplication(sys.argv[:1])  # noqa: F841 - QImage needs it
    svg = ICONS / "xmodal.svg"
    images = {}
    for size in SIZES:
        png = render(svg, size)
        (ICONS / f"xmodal-{size}.png").write_bytes(png)
        images[size] = Image.open(io.BytesIO(png))
    images[256].save(ICONS / "xmodal.ico", sizes=[(s, s) for s in SIZES], append_images=[images[s] for s in SIZES])
    print(f"wrote {len(SIZES)} PNGs and xmodal.ico to {ICONS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
