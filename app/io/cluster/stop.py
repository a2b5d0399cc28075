"""Cancelling a shard's query: the client sets a dask ``Event``, the shard's task looks at it between documents.

Looking is a round trip to the scheduler, so :class:`StopWatch` looks at most every :data:`POLL_S` seconds.
"""

from __future__ import annotations

import time

POLL_S = 0.25


class Stopped(Exception):
    """Raised inside the excerpt search when the client's stop event is set (caught by the task)."""


class StopWatch:
    """Looks at a stop event at most every :data:`POLL_S` seconds (None: never stopped)."""

    def __init__(self, event):
        self.event, self._next, self._set = event, 0.0, False

    def stopped(self) -> bool:
        if self.event is None or self._set:
            return self._set
        now = time.monotonic()
        if now >= self._next:
            self._next = now + POLL_S
            self._set = bool(self.event.is_set())
        return self._set


def stop_event(name: str | None):
    """The dask ``Event`` ``name`` as seen from this task (None without a name)."""
    if name is None:
        return None
    from distributed import Event, get_client

    return Event(name, client=get_client())
