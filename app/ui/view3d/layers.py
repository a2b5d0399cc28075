"""Layers: what a panel draws in a 3D view besides the open document, without touching the view's actors.

A panel builds a :class:`SceneLayer` and hands it to :meth:`View3D.add_layer`
under a name; the view attaches it to its plotter, and when the layer
``covers_body`` (the live figure of a connected device, say) the view itself
hides the document's body and floor and aims its camera at :attr:`SceneLayer.view`
until the layer is removed.  Panels never reach into the view's scene or camera.

Where new drawings go: a subclass of :class:`SceneLayer` next to the panel that
owns it (or here, when several panels share it, like
:class:`~app.ui.view3d.live_figure.LiveFigureLayer`).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LayerView:
    """Where the camera looks while a covering layer is shown.

    Attributes
    ----------
    direction : (3,) float
        From the focal point towards the camera.
    up : (3,) float
        View-up.
    bounds : (6,) float, metres
        (xmin, xmax, ymin, ymax, zmin, zmax) fitted into the view.
    """

    direction: tuple
    up: tuple
    bounds: tuple


class SceneLayer:
    """Base class of the layers; subclasses create their actors in :meth:`attach`, remove them in :meth:`detach`.

    Class attributes
    ----------------
    covers_body : bool
        While shown, the document's body, floor and triads are hidden (they would stand in the way).
    view : LayerView or None
        The camera while the layer covers the body (None keeps the camera).
    priority : int
        Of several covering layers only the one of highest priority (the latest among equals) is shown;
        the others are detached until it is removed (e.g. the live figure over an inertial file's frames).
    """

    covers_body = False
    view: LayerView | None = None
    priority = 0

    def __init__(self):
        self.plotter = None

    def attach(self, plotter) -> None:
        """Create the actors in ``plotter`` (a pyvista plotter); called by the view."""
        self.plotter = plotter

    def detach(self) -> None:
        """Remove the actors; called by the view (after this the layer may be attached again)."""
        self.plotter = None

    @property
    def attached(self) -> bool:
        return self.plotter is not None
