"""Screen-space picking of markers and sensors.

VTK's pickers cast rays against rendered geometry, which for sphere-sprites and
thin lines misses easily and costs a render pass.  Here the few dozen candidate
points are projected with the camera's composite matrix and the nearest one
within a pixel radius wins: exact, cheap, and testable without a mouse.
"""

from __future__ import annotations

import numpy as np

PICK_RADIUS_PX = 14.0


def project_to_display(renderer, points: np.ndarray) -> np.ndarray:
    """(N, 2) VTK display coordinates (pixels, origin bottom-left) of (N, 3) world points.

    Points behind the camera or NaN come out as NaN.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    camera = renderer.GetActiveCamera()
    matrix = camera.GetCompositeProjectionTransformMatrix(renderer.GetTiledAspectRatio(), -1, 1)
    m = np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)])
    clip = np.column_stack([points, np.ones(len(points))]) @ m.T
    with np.errstate(invalid="ignore", divide="ignore"):
        ndc = clip[:, :3] / clip[:, 3:4]
    ndc[clip[:, 3] <= 0] = np.nan
    width, height = renderer.GetSize()
    x0, y0 = renderer.GetOrigin()
    return np.column_stack([(ndc[:, 0] + 1) * 0.5 * width + x0, (ndc[:, 1] + 1) * 0.5 * height + y0])


def nearest_within(display_xy: np.ndarray, x: float, y: float, radius: float = PICK_RADIUS_PX) -> int | None:
    """Index of the projected point nearest to display ``(x, y)`` if within ``radius`` pixels."""
    if len(display_xy) == 0:
        return None
    dist = np.hypot(display_xy[:, 0] - x, display_xy[:, 1] - y)
    dist = np.where(np.isfinite(dist), dist, np.inf)
    best = int(np.argmin(dist))
    return best if dist[best] <= radius else None


def qt_to_display(widget, x: float, y: float) -> tuple[float, float]:
    """Qt widget coordinates (logical, origin top-left) to VTK display pixels (origin bottom-left)."""
    ratio = widget.devicePixelRatioF()
    return x * ratio, (widget.height() - y) * ratio
