"""Camera framing for the 3D views: fit a set of body points into the view, tightly.

VTK's ``ResetCamera`` fits the bounding *sphere* of the bounds, which leaves a
standing body small in a wide view and ignores the view's aspect ratio.
:func:`frame_points` instead places the camera along a direction so that every
given point projects inside the view with a margin, and sets the clipping range
from the same points, so a body moving anywhere inside them is never clipped
(the renderer does not reset the clipping range by itself between renders).
"""

from __future__ import annotations

import numpy as np

MIN_EXTENT_M = 0.2  # a single point (or a body collapsed to one) still gets a sensible view


def finite_points(points: np.ndarray) -> np.ndarray:
    """(K, 3) finite rows of (..., 3) ``points`` (metres)."""
    xyz = np.asarray(points, dtype=float).reshape(-1, 3)
    return xyz[np.isfinite(xyz).all(axis=1)]


def frame_points(renderer, points: np.ndarray, direction, up, margin: float = 0.08) -> bool:
    """Look at ``points`` from ``direction`` (towards the camera) with ``up`` roughly up, all in view.

    Parameters
    ----------
    renderer : pyvista.Renderer
        Its camera is moved; its viewport's aspect ratio is used.
    points : (..., 3) float, metres
        What must be visible (NaN rows ignored).
    direction, up : (3,) float
        Camera direction from the focal point and view-up (need not be unit or orthogonal).
    margin : float
        Fraction of the view left free around the points.

    Returns
    -------
    bool
        False (camera untouched) when there is no finite point.
    """
    xyz = finite_points(points)
    if not len(xyz):
        return False
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    v_up = np.asarray(up, float) - np.dot(up, d) * d
    v_up /= np.linalg.norm(v_up)
    right = np.cross(v_up, d)
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    centre = (lo + hi) / 2
    rel = xyz - centre
    u, v, w = np.abs(rel @ right), np.abs(rel @ v_up), rel @ d  # w > 0: nearer the camera
    width, height = renderer.GetSize()
    aspect = width / height if width > 0 and height > 0 else 1.0
    camera = renderer.GetActiveCamera()
    tan_half = np.tan(np.radians(camera.GetViewAngle()) / 2)
    half = np.maximum(np.maximum(v, u / aspect), MIN_EXTENT_M / 2) * (1 + 2 * margin)
    distance = float(np.max(w + half / tan_half))  # the nearest points need the most room
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*(centre + distance * d))
    camera.SetViewUp(*v_up)
    depth = max(float(np.ptp(w)), MIN_EXTENT_M)
    camera.SetClippingRange(max(distance - w.max() - depth, 1e-3), distance - w.min() + depth)
    return True
