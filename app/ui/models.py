"""How widgets listen to the Qt-free models (:mod:`app.state`).

:func:`listen` is the way: the model's ``subscribe``, undone when the widget is
destroyed.  :class:`ModelSignals` is a thin Qt adapter over the same
``subscribe`` (one signal per model, ``changed(event, value)``) for code that
wants a Qt connection.  Models are changed on the GUI thread, so events arrive
directly, in the order of the changes.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal


class ModelSignals(QObject):
    """Re-emits every notification of ``model`` (an :class:`~app.state.observable.Observable`) as ``changed``."""

    changed = Signal(str, object)

    def __init__(self, model, parent: QObject | None = None):
        super().__init__(parent)
        self.model = model
        unsubscribe = model.subscribe(self._emit)
        self.destroyed.connect(lambda *_: unsubscribe())  # the model must not call a deleted QObject

    def _emit(self, event: str, value) -> None:
        self.changed.emit(event, value)

    def on(self, event: str, slot) -> None:
        """Call ``slot(value)`` whenever ``event`` is notified."""
        self.changed.connect(lambda name, value: slot(value) if name == event else None)


def listen(owner: QObject, model, listener) -> None:
    """Subscribe ``listener(event, value)`` to ``model`` for as long as ``owner`` (a widget) lives.

    The way a widget subscribes to a model (see docs/architecture.md, "Models and events"): the
    model's :meth:`~app.state.observable.Observable.subscribe`, undone when ``owner`` is destroyed, so
    a model never calls into a deleted widget.
    """
    unsubscribe = model.subscribe(listener)
    owner.destroyed.connect(lambda *_: unsubscribe())

