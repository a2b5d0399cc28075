"""The application's mouse and key handling in the 3D views, replacing VTK's defaults.

VTK's interactor styles act on keys of their own: ``s``/``w`` switch every actor
to surface/wireframe, ``r`` resets the camera, ``3`` turns on red/blue stereo,
``e``/``q`` close the render window, ``f`` flies to the picked point, ``p``
picks, ``j``/``t`` switch joystick/trackball; pyvista adds more (``v``, ``+``/``-``,
…).  None of that matches the menus and some of it cannot be undone from them,
so here: :class:`AppInteractorStyle` (trackball camera: left drag turns, middle or
Shift+left pans, right drag or wheel zooms) ignores every key, pyvista's key
callbacks are cleared, and :class:`KeysToWindow` keeps Qt's key events away from
VTK altogether.  Keys reach the window's shortcuts (QAction, see
:mod:`app.ui.window.actions`), which Qt matches before the 3D widget sees a key.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject
from vtkmodules.vtkInteractionStyle import vtkInteractorStyleTrackballCamera

KEY_EVENTS = (QEvent.Type.KeyPress, QEvent.Type.KeyRelease)


def _ignore(_obj, _event) -> None:
    """An observer that does nothing: with it attached the style skips its built-in key handling."""


class AppInteractorStyle(vtkInteractorStyleTrackballCamera):
    """Trackball camera with no key bindings (``OnChar``/``OnKeyPress`` are never reached)."""

    def __init__(self):
        super().__init__()
        for event in ("CharEvent", "KeyPressEvent", "KeyReleaseEvent"):
            self.AddObserver(event, _ignore)


class KeysToWindow(QObject):
    """Event filter on a VTK widget: key events stop here instead of reaching VTK's interactor."""

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        if event.type() in KEY_EVENTS:
            event.ignore()  # unhandled: Qt passes it on to the parent widgets, never to VTK
            return True
        return False


def install_app_interaction(plotter) -> AppInteractorStyle:
    """Give a pyvistaqt plotter the application's interaction; returns the style (keep it alive)."""
    style = AppInteractorStyle()
    plotter.iren.clear_key_event_callbacks()
    plotter.iren.style = style
    plotter.iren.update_style()
    keys = KeysToWindow(plotter.interactor)
    plotter.interactor.installEventFilter(keys)
    plotter._xmodal_keys = keys  # the filter lives as long as the widget
    return style
