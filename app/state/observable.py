"""Publish/subscribe without Qt: the application state tells its listeners what changed.

A model calls :meth:`Observable.notify` with an event name and a value after
each change; subscribers are plain callables ``fn(event, value)``.  The Qt
layer adapts a model with one small QObject whose signal re-emits the events
(:class:`app.ui.models.ModelSignals`), so widgets connect to Qt signals and
the state itself stays importable (and testable) without Qt.  Notifications run
on the thread that made the change; models are changed on the GUI thread only
(workers hand their results back first), which keeps the order of events.
"""

from __future__ import annotations

from typing import Callable

Listener = Callable[[str, object], None]


class Observable:
    """Base of the models: :meth:`subscribe` a listener, :meth:`notify` them all."""

    def __init__(self):
        self._listeners: list[Listener] = []

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Call ``listener(event, value)`` after every change; returns a function that unsubscribes it."""
        self._listeners.append(listener)

        def unsubscribe() -> None:
            if listener in self._listeners:
                self._listeners.remove(listener)
        return unsubscribe

    def notify(self, event: str, value=None) -> None:
        for listener in list(self._listeners):
            listener(event, value)
