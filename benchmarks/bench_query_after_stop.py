"""Query by performance: time from pressing stop to the ranked list, and the GUI's longest stall.

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_query_after_stop.py \
        [--data ../shared/data] [--library DIR] [--seconds 5] [--searches 20] [--no-open]

The library is the HDM05 cut database (``hdm05/cut_amc``, 287 AMC motions, ASF
files in ``hdm05/asf``), indexed once into ``--library`` (kept between runs;
a temporary folder by default).  The real window with the panels installed
records ``--seconds`` from the demo device (the Xbus Master simulator, five
MTx at 100 Hz), then presses stop.  Printed:

* stop → ranked list: until the retrieval panel's table holds the ranking (the
  recorder stops and writes its exports, the take is read back, features at the
  library rate, top-k over the library), per phase;
* the GUI's longest stall: the largest gap between ticks of a 10 ms ``QTimer``
  during that interval, and while ``--searches`` re-rankings run back to back.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.ui.event_wait import wait_until as _wait_until  # noqa: E402


def wait_until(condition, timeout_s: float = 120.0) -> None:
    _wait_until(condition, timeout_s, poll_ms=2)  # fine polling: the stop-to-ranking time is measured


class StallMeter:
    """Largest gap between the ticks of a 10 ms timer (the GUI thread's longest stall)."""

    def __init__(self):
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(self._tick)
        self.last = None
        self.worst = 0.0

    def _tick(self) -> None:
        now = time.perf_counter()
        if self.last is not None:
            self.worst = max(self.worst, now - self.last)
        self.last = now

    def start(self) -> None:
        self.last, self.worst = time.perf_counter(), 0.0
        self.timer.start()

    def stop(self) -> float:
        self.timer.stop()
        return self.worst


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--library", type=Path, default=None)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--searches", type=int, default=20)
    parser.add_argument("--disconnect", action="store_true",
                        help="disconnect after stop, so the re-rankings run without the live preview")
    parser.add_argument("--no-open", action="store_true",
                        help="do not open the take in the window (separates the window's document load)")
    args = parser.parse_args()
    cut = args.data / "hdm05" / "cut_amc"
    if not cut.is_dir():
        print(f"{cut}: not found; this benchmark needs the HDM05 cut database")
        return 1
    temp = Path(tempfile.mkdtemp(prefix="xmodal-bench-"))
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(temp / "settings"))
    library = args.library or temp / "library"
    from app.io.library import index_folder
    t = time.perf_counter()
    report = index_folder(cut, library)
    print(f"library {library}: {report.summary()} in {time.perf_counter() - t:.1f} s")

    app = QApplication.instance() or QApplication(sys.argv)
    from app.state.capture.device import DEMO_PORT
    from app.ui.window.main_window import MainWindow
    window = MainWindow()
    window.resize(1500, 900)
    window.show()
    panels = window.panels  # the window installs them
    capture, retrieval = panels["capture"], panels["retrieval"]
    capture.form.set_out_root(temp / "takes")
    if args.no_open:
        capture.open_path = None
    retrieval.open_library(library)
    wait_until(lambda: retrieval.opened is not None)
    n_docs = len(retrieval.opened.library.documents)
    capture.form.port_box.setCurrentText(DEMO_PORT)
    capture.connect_device()
    wait_until(lambda: capture.state == "connected")
    capture.record()
    wait_until(lambda: capture.state == "recording")
    wait_until(lambda: capture.preview.last_status is not None and capture.preview.last_status.elapsed_s >= args.seconds)

    marks = {}
    capture.recordingFinished.connect(lambda _f: marks.setdefault("written", time.perf_counter()))
    retrieval.rankingChanged.connect(lambda: marks.setdefault("ranked", time.perf_counter()))
    meter = StallMeter()
    meter.start()
    t0 = time.perf_counter()
    capture.stop()
    wait_until(lambda: "ranked" in marks)
    stall_stop = meter.stop()
    samples = capture.last_result.status.samples
    print(f"recorded {samples} samples ({samples / 100:.1f} s at 100 Hz, 5 MTx); library {n_docs} documents, "
          f"feature set {retrieval.feature_set}")
    print(f"stop -> exports written: {marks['written'] - t0:.3f} s")
    print(f"stop -> ranked list:     {marks['ranked'] - t0:.3f} s")
    print(f"longest GUI stall during it: {stall_stop * 1000:.1f} ms")

    if args.disconnect:
        capture.disconnect_device()
        wait_until(lambda: capture.state == "idle")
    times = []
    meter.start()
    for fs in ["a", "ahat", "ghat"] * (args.searches // 3 + 1):
        marks.pop("ranked", None)
        t = time.perf_counter()
        retrieval.feature_box.setCurrentIndex(retrieval.feature_box.findData(fs))
        if "ranked" not in marks and not retrieval.search_tasks.running:
            retrieval.search()  # same set as before: the combo did not change
        wait_until(lambda: "ranked" in marks)
        times.append(marks["ranked"] - t)
        if len(times) >= args.searches:
            break
    stall_search = meter.stop()
    times.sort()
    print(f"re-ranking ({'preview off' if args.disconnect else 'preview running'}; "
          f"cached query, {len(times)} searches): median {times[len(times) // 2] * 1000:.1f} ms, "
          f"max {times[-1] * 1000:.1f} ms; longest GUI stall {stall_search * 1000:.1f} ms")
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
