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


def frame_points(renderer, points: np.ndarray, direction, up, margin: float = 0.08, zoom: float = 1.0) -> bool:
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
    zoom : float
        The camera's distance over the one that fits the points (the user's zoom while following:
        < 1 nearer, > 1 farther).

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
    distance = float(np.max(w + half / tan_half)) * zoom  # the nearest points need the most room
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*(centre + distance * d))
    camera.SetViewUp(*v_up)
    depth = max(float(np.ptp(w)), MIN_EXTENT_M)
    camera.SetClippingRange(max(distance - w.max() - depth, 1e-3), distance - w.min() + depth)
    return True


ZOOM_RANGE = (0.1, 20.0)  # the user's zoom factor while following, nearest and farthest
FOLLOW_WINDOW_S = 1.0  # either side of the frame shown: the body's reach over this is kept in view
FOLLOW_SAMPLES = 20  # poses sampled on each side (a fixed grid of frames, so the framed set slides)


def window_frames(frame: int, n_frames: int, rate: float, half_window_s: float = FOLLOW_WINDOW_S) -> np.ndarray:
    """Frames framed while following ``frame``: itself and a fixed grid of frames within ``half_window_s``.

    The grid is anchored at frame 0 (not at ``frame``), so from one frame to the next the set gains
    or loses only its end poses, and the framed extent changes as smoothly as the body moves.
    """
    half = max(int(round(half_window_s * rate)), 0)
    step = max(half // FOLLOW_SAMPLES, 1)
    lo, hi = max(frame - half, 0), min(frame + half, n_frames - 1)
    grid = np.arange(-(-lo // step) * step, hi + 1, step)
    return np.union1d(grid, [min(max(frame, 0), n_frames - 1)]).astype(int)


class FollowCamera:
    """Keeps a moving body in one renderer's view: pans *and* zooms to the body's reach over a short window.

    The direction the camera looks from and its view-up are the renderer's current ones, so a camera the
    user turned stays turned; the distance follows the body (a jumping jack's raised arms, a walk across
    the room), with the extent over :data:`FOLLOW_WINDOW_S` either side, so the view does not pump with
    every step.

    A zoom of the user's (the wheel, a right drag: anything that changes the camera's distance between two
    followed frames) sticks: it is kept as a factor :attr:`zoom` on the distance that fits the body, so
    following goes on panning and zooming with the body, nearer or farther by that factor (issue 24: the
    next followed frame used to undo a wheel zoom).  A camera preset frames with ``reset_zoom``.

    Parameters
    ----------
    points : (F, N, 3) float, metres
        The body's points per frame (NaN where missing).
    rate : float
        Frames per second of ``points``.
    margin : float
        Fraction of the view left free around the framed points.
    """

    def __init__(self, points: np.ndarray, rate: float, margin: float = 0.08):
        self.points, self.rate, self.margin = points, float(rate), margin
        self.zoom = 1.0  # the user's zoom: the camera's distance over the one that fits the body
        self._distance: float | None = None  # the distance this follower left the camera at

    def forget_camera(self) -> None:
        """The camera was placed by someone else (a restored session): its distance is no user zoom."""
        self._distance = None

    def framed_points(self, frame: int) -> np.ndarray:
        """(K, 3) the points kept in view while ``frame`` is shown.

        The poses of the window are drawn towards the shown pose's centre the farther they are from it in
        time (fully at the window's ends), so a pose entering the window moves the camera by nothing and
        the shown pose is always entirely in view.
        """
        n_frames = len(self.points)
        frames = window_frames(frame, n_frames, self.rate)
        now = finite_points(self.points[min(max(frame, 0), n_frames - 1)])
        if not len(now):
            return finite_points(self.points[frames])
        centre = (now.min(axis=0) + now.max(axis=0)) / 2
        half = max(FOLLOW_WINDOW_S * self.rate, 1.0)
        weight = 1.0 - (np.abs(frames - frame) / (half + 1.0)) ** 2  # 1 at the shown frame, ~0 at the ends
        poses = centre + (self.points[frames] - centre) * weight[:, None, None]
        return finite_points(poses)

    def frame(self, renderer, frame: int, reset_zoom: bool = False) -> bool:
        """Move ``renderer``'s camera so the body around ``frame`` is in view, at the user's zoom (1 after
        ``reset_zoom``); False if no point is finite."""
        camera = renderer.GetActiveCamera()
        direction = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
        distance = float(np.linalg.norm(direction))
        if not distance:
            return False
        if reset_zoom:
            self.zoom = 1.0
        elif self._distance is not None and abs(distance - self._distance) > 1e-6 * self._distance:
            self.zoom = float(np.clip(self.zoom * distance / self._distance, *ZOOM_RANGE))  # zoomed since
        up = np.asarray(camera.GetViewUp(), float)
        if np.linalg.norm(np.cross(direction, up)) < 1e-9 * distance:
            up = np.array([1.0, 0.0, 0.0])  # looking straight along the up axis: any other up does
        if not frame_points(renderer, self.framed_points(frame), direction, up, self.margin, self.zoom):
            return False
        self._distance = float(camera.GetDistance())
        return True
