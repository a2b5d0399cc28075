"""A time span of the shown motion that several panels share (seconds), owned by a Qt-free model.

Two live in a window (:class:`~app.ui.window.main_window.MainWindow`):

* the **query range** -- the stretch of the shown file the retrieval panel
  searches with ("time range selected in the plots").  The retrieval panel
  shows or hides it and reads it; the plots panel draws it and writes the
  user's drags back (:meth:`TimeRange.set_span`);
* the **plots' view range** -- the time range the plots show.  The plots panel
  writes it when the user zooms or pans; the calibration view reads it
  ("fit window = range shown on the plots").

No panel reads another panel's pyqtgraph items: they share these models.

==========  ===============================================================
``span``    the new ``(start_s, stop_s)`` (start <= stop), or None: no span
``shown``   whether the span is drawn (bool)
==========  ===============================================================
"""

from __future__ import annotations

import math

from app.state.observable import Observable


class TimeRange(Observable):
    """A span ``(start_s, stop_s)`` in seconds (or None) and whether it is drawn.

    Setters notify only on a real change, so a view that writes back the span it
    is drawing causes no echo.
    """

    def __init__(self, span: tuple[float, float] | None = None, shown: bool = False):
        super().__init__()
        self.span: tuple[float, float] | None = None if span is None else self._checked(span)
        self.shown = bool(shown)

    @staticmethod
    def _checked(span) -> tuple[float, float]:
        start, stop = (float(v) for v in span)
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ValueError(f"time range ({start}, {stop}) s: both ends must be finite")
        return (start, stop) if start <= stop else (stop, start)

    def set_span(self, start_s: float, stop_s: float) -> None:
        """Make the span ``(start_s, stop_s)`` seconds (swapped if given backwards)."""
        span = self._checked((start_s, stop_s))
        if span != self.span:
            self.span = span
            self.notify("span", span)

    def clear(self) -> None:
        """No span (e.g. another motion is shown)."""
        if self.span is not None:
            self.span = None
            self.notify("span", None)

    def set_shown(self, shown: bool) -> None:
        if bool(shown) != self.shown:
            self.shown = bool(shown)
            self.notify("shown", self.shown)

    def frames(self, rate: float) -> tuple[int, int] | None:
        """The span as frames ``(start, stop)`` at ``rate`` Hz (stop exclusive, the frame at stop_s included),
        or None without a span."""
        if self.span is None:
            return None
        start, stop = self.span
        return round(start * rate), round(stop * rate) + 1
