"""What the GUI thread did during a benchmark: every Qt event it dispatched, every garbage collection and
every VTK render, timed, and the contributors to the event loop's long stalls (benchmark-only instrument).

:class:`TracingApplication` is a ``QApplication`` whose ``notify`` times each event delivered on the GUI
thread (wall and thread-CPU time; nested deliveries, e.g. the paint of each widget inside the window's
update request, are kept with their depth).  :meth:`GuiTrace.watch_render` adds the VTK render window's
``Start``/``EndEvent`` (the render and its read-back), :meth:`GuiTrace.watch_gc` Python's collections on
every thread.  :meth:`GuiTrace.stall_table` takes the 5 ms tick times of the benchmark's stall clock and,
for every tick later than ``limit_ms``, adds up what ran between it and the tick before: the table says,
per contributor, in how many of those ticks it ran and the milliseconds it took there.  Time inside no
traced event is "outside any event": the GIL or the CPU not given to the GUI thread before a dispatch,
or events under the recording threshold.
"""

from __future__ import annotations

import gc
import threading
import time
from collections import defaultdict

import numpy as np
from PySide6.QtCore import QObject, QTimer
from PySide6.QtWidgets import QApplication, QWidget

KEEP_S = 0.0005  # events shorter than this are not kept (the 5 ms clock's own ticks, most posted events)


class GuiTrace:
    """The records: ``(start, wall_s, cpu_s, depth, name)`` per event, render and collection."""

    def __init__(self):
        self.events: list[tuple[float, float, float, int, str]] = []
        self.depth = 0
        self.names: dict[int, str] = {}  # id(QObject) -> a name given by the benchmark
        self.enabled = False
        self._gui = threading.get_ident()
        self._render_start: tuple[float, float] | None = None
        self._gc_start: dict[int, tuple[float, float]] = {}

    def name(self, obj: QObject, what: str) -> None:
        """Call ``obj`` (a timer, a widget) ``what`` in the tables."""
        self.names[id(obj)] = what

    def describe(self, receiver: QObject, kind: str) -> str:
        try:
            return self._describe(receiver, kind)
        except RuntimeError:  # deleted by the event (DeferredDelete)
            return f"{kind}: {type(receiver).__name__}"

    def _describe(self, receiver: QObject, kind: str) -> str:
        given = self.names.get(id(receiver))
        if given is not None:
            return f"{kind}: {given}"
        if isinstance(receiver, QTimer) or kind == "Timer":
            parent = receiver.parent()
            return f"{kind}: {type(receiver).__name__} of {type(parent).__name__ if parent else 'nothing'}"
        if isinstance(receiver, QWidget):
            owner = receiver
            while owner is not None and self.names.get(id(owner)) is None:
                owner = owner.parentWidget()
            where = self.names.get(id(owner), "") if owner is not None else ""
            return f"{kind}: {type(receiver).__name__}" + (f" in {where}" if where else "")
        return f"{kind}: {type(receiver).__name__}"

    def record(self, start: float, wall: float, cpu: float, depth: int, name: str) -> None:
        if self.enabled and wall >= KEEP_S:
            self.events.append((start, wall, cpu, depth, name))

    def watch_render(self, render_window, what: str = "VTK render + read-back") -> None:
        """Time every render of ``render_window`` (depth: nested in whatever event asked for it)."""
        def started(*_args):
            self._render_start = (time.perf_counter(), time.thread_time())

        def ended(*_args):
            if self._render_start is not None:
                t0, c0 = self._render_start
                self.record(t0, time.perf_counter() - t0, time.thread_time() - c0, max(self.depth, 1), what)
                self._render_start = None

        render_window.AddObserver("StartEvent", started)
        render_window.AddObserver("EndEvent", ended, -1.0)  # after the view's read-back (priority 0)

    def watch_gc(self) -> None:
        """Time Python's garbage collections (any thread; those off the GUI thread are named so)."""
        def callback(phase, info):
            ident = threading.get_ident()
            if phase == "start":
                self._gc_start[ident] = (time.perf_counter(), time.thread_time())
            elif ident in self._gc_start:
                t0, c0 = self._gc_start.pop(ident)
                where = "" if ident == self._gui else " (another thread)"
                self.record(t0, time.perf_counter() - t0, time.thread_time() - c0, max(self.depth, 1),
                            f"gc.collect generation {info['generation']}{where}")

        gc.callbacks.append(callback)

    def stall_table(self, ticks: np.ndarray, period_ms: float = 5.0, limit_ms: float = 40.0) -> str:
        """What ran in the gaps before the ticks later than ``limit_ms``: contributors by their time there."""
        ticks = np.asarray(ticks, float)
        late = np.flatnonzero(np.diff(ticks) * 1e3 - period_ms > limit_ms)
        if not len(late):
            return f"no tick later than {limit_ms:g} ms"
        events = sorted(self.events)
        starts = np.array([e[0] for e in events]) if events else np.zeros(0)
        per: dict[str, list] = defaultdict(lambda: [0, 0.0, 0.0, []])  # ticks, wall ms, cpu ms, per-tick ms
        gap_total = 0.0
        for i in late:
            a, b = ticks[i], ticks[i + 1]
            gap_total += (b - a) * 1e3
            inside: dict[str, list] = defaultdict(lambda: [0.0, 0.0])
            covered = []
            for k in range(max(0, np.searchsorted(starts, a - 1.0)), np.searchsorted(starts, b)):
                t0, wall, cpu, depth, name = events[k]
                lo, hi = max(t0, a), min(t0 + wall, b)
                if hi <= lo:
                    continue
                share = (hi - lo) / wall if wall > 0 else 0.0
                inside[name][0] += (hi - lo) * 1e3
                inside[name][1] += cpu * share * 1e3
                if depth == 0:
                    covered.append((lo, hi))
            busy = sum(hi - lo for lo, hi in _merge(covered)) * 1e3
            inside["(outside any top-level event: GIL/CPU wait, short events)"] = [(b - a) * 1e3 - busy, 0.0]
            for name, (wall, cpu) in inside.items():
                row = per[name]
                row[0] += 1
                row[1] += wall
                row[2] += cpu
                row[3].append(wall)
        lines = [f"{len(late)} ticks later than {limit_ms:g} ms (of {len(ticks) - 1}); their gaps {gap_total:.0f} ms "
                 f"in all. Per contributor (nested rows are inside the top-level ones above them; 'cpu' is the GUI "
                 f"thread's CPU time, the rest of 'wall' it waited for the CPU, the GIL or the X server):",
                 f"{'contributor':78s} {'ticks':>5s} {'wall ms':>8s} {'cpu ms':>7s} {'median/tick':>11s}"]
        for name, (n, wall, cpu, each) in sorted(per.items(), key=lambda kv: -kv[1][1]):
            if wall >= 0.01 * gap_total:
                lines.append(f"{name[:78]:78s} {n:5d} {wall:8.0f} {cpu:7.0f} {np.median(each):11.1f}")
        return "\n".join(lines)

    def summary(self, seconds: float, top: int = 14) -> str:
        """Every kept event by name: count per second, median and max ms, total share of the wall time."""
        per: dict[str, list] = defaultdict(list)
        for _t0, wall, cpu, depth, name in self.events:
            per[(depth > 0, name)].append((wall * 1e3, cpu * 1e3))
        rows = sorted(per.items(), key=lambda kv: -sum(w for w, _ in kv[1]))[:top]
        lines = [f"{'GUI-thread event (nested: inside another)':78s} {'per s':>6s} {'median':>7s} {'p99':>7s} "
                 f"{'max':>7s} {'busy %':>6s}"]
        for (nested, name), values in rows:
            wall = np.array([w for w, _ in values])
            lines.append(f"{('  ' if nested else '') + name[:76]:78s} {len(wall) / seconds:6.1f} "
                         f"{np.median(wall):7.1f} {np.percentile(wall, 99):7.1f} {wall.max():7.1f} "
                         f"{100 * wall.sum() / 1e3 / seconds:6.1f}")
        return "\n".join(lines)


def _merge(spans):
    merged = []
    for lo, hi in sorted(spans):
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return merged


class TracingApplication(QApplication):
    """A ``QApplication`` that times every event delivered on the GUI thread into :attr:`trace`."""

    def __init__(self, argv):
        super().__init__(argv)
        self.trace = GuiTrace()

    def notify(self, receiver, event):  # noqa: D102 - Qt override
        trace = self.trace
        kind = event.type().name
        t0, c0 = time.perf_counter(), time.thread_time()
        trace.depth += 1
        try:
            return super().notify(receiver, event)
        finally:
            trace.depth -= 1
            wall = time.perf_counter() - t0
            if wall >= KEEP_S and trace.enabled:
                trace.record(t0, wall, time.thread_time() - c0, trace.depth, trace.describe(receiver, kind))
