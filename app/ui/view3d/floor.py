"""The floor under the body in the 3D view: a grid of long lines on z = 0."""

from __future__ import annotations

import numpy as np
import pyvista as pv


def floor_grid(size: float, centre: tuple, spacing: float = 0.5) -> pv.PolyData:
    """A square grid of lines on z = 0, ``size`` metres wide around ``centre``, one line per ``spacing``.

    Long lines rather than a plane's wireframe: a wireframe draws every square's four edges, so each
    inner edge twice, and with software GL the floor then cost a third of a frame's render.
    """
    ticks = np.arange(-size / 2, size / 2 + spacing / 2, spacing)
    n, half = len(ticks), size / 2
    points = np.zeros((4 * n, 3))
    points[0:n, 0], points[n:2 * n, 0] = ticks, ticks  # lines along y
    points[0:n, 1], points[n:2 * n, 1] = -half, half
    points[2 * n:3 * n, 1], points[3 * n:, 1] = ticks, ticks  # lines along x
    points[2 * n:3 * n, 0], points[3 * n:, 0] = -half, half
    points[:, :2] += centre[:2]
    starts = np.r_[np.arange(n), np.arange(2 * n, 3 * n)]
    lines = np.column_stack([np.full(2 * n, 2), starts, starts + n]).ravel()
    return pv.PolyData(points, lines=lines)
