"""When the 3D view renders: once per asked-for change, paced, and never inside the window's repaint.

:class:`RenderPacer` is the clock of one :class:`~app.ui.view3d.raster_plotter.RasterView`:
:meth:`RenderPacer.request` (every change of the scene asks) starts one single-shot timer,
due :data:`RENDER_INTERVAL_MS` after the previous render ended at the earliest, and however
many requests come before it fires, it renders once.  The render runs in that timer's
own event, not in the widget's ``paintEvent``: a window repaint only copies the last
image.  Rendered in the paint, the software-GL render (10-40 ms with llvmpipe) became
part of whatever repaint of the window came next, and the plots' panes force one
each time their scene changes (``QGraphicsView`` flushes its window's update request
after processing the scene's changes): the preview's plot paints and the render then ran as
one 60-140 ms block of the GUI thread, the event-loop stalls of issue 21
(``benchmarks/bench_live_reconstruction.py --trace``).  The interval is
about a screen refresh: the live body's 100 Hz poses would otherwise ask for up to 100
renders a second, more than a screen shows.
"""

from __future__ import annotations

import time
from typing import Callable

from PySide6.QtCore import QObject, Qt, QTimer

RENDER_INTERVAL_MS = 16  # a screen refresh: at most ~60 renders a second, fewer as a render costs more


class RenderPacer(QObject):
    """Calls ``render()`` once per burst of :meth:`request`, at least ``interval_ms`` after the last render ended.

    Parameters
    ----------
    render : callable
        Renders now (the view checks itself whether it is shown; a view that cannot render stays stale
        and renders at its next paint).
    interval_ms : int
        The least time from the end of one render to the start of the next, milliseconds: the event loop's
        own time between two renders, whatever a render costs.
    """

    def __init__(self, render: Callable[[], None], interval_ms: int = RENDER_INTERVAL_MS,
                 parent: QObject | None = None):
        super().__init__(parent)
        self._render = render
        self.interval_ms = int(interval_ms)
        self._last = -1e9  # time.monotonic() when the last render ended
        self.timer = QTimer(self)
        self.timer.setSingleShot(True)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)  # a 16 ms coarse timer may come 5 % late
        self.timer.timeout.connect(self._fire)

    @property
    def pending(self) -> bool:
        """A render is asked for and not done yet."""
        return self.timer.isActive()

    def request(self) -> None:
        """Render soon: at once after the event loop's next turn, or when the interval since the last is over."""
        if self.timer.isActive():
            return
        wait_ms = self.interval_ms - (time.monotonic() - self._last) * 1e3
        self.timer.start(max(0, round(wait_ms)))

    def rendered(self) -> None:
        """A render happened (whoever asked for it: a camera drag, a screenshot): the interval starts again."""
        self._last = time.monotonic()

    def _fire(self) -> None:
        self._render()
