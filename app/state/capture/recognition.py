"""The live ranking of one window, without Qt: what the capture panel's "Live ranking" shows.

:class:`RecognitionState` holds the newest :class:`~app.state.capture.recognizer.LiveRanking`
and a status line that says why there is none (no library open, no device
streaming, the library lacks the device's body places).  Its events:

==========  ===============================================================
``ranking``  a new :class:`~app.state.capture.recognizer.LiveRanking` (or None: cleared)
``status``   the status line (str)
==========  ===============================================================

The functions below are the work; they run in a
:class:`~app.ui.workers.tasks.TaskRunner` worker (``state`` first), never on
the GUI thread: :func:`prepare` cuts the library into snippets (and compiles
the matcher on a cold cache), :func:`recognize_step` feeds the samples that
arrived since the previous step and returns the rankings of the steps they completed.
"""

from __future__ import annotations

from collections import deque

from app.state.capture.recognizer import LiveRanking, LiveRecognizer, RecognitionSettings
from app.state.observable import Observable

#: Preferred feature set for live recognition: the local accelerations ranked the demo performer's classes best
#: (benchmarks/bench_live_recognition.py), then the pitch/roll sets.
FEATURE_PREFERENCE = ("a", "ahat", "ghat")
NO_LIBRARY = "Open a library (Retrieval ▸ Open library…) to rank its classes live while the device moves"
NO_DEVICE = "Connect a device (or the demo device): the last {window:g} s are ranked every {step:g} s"


class RecognitionState(Observable):
    """The newest live ranking, the chosen feature set and a status line (changed on the GUI thread)."""

    def __init__(self, settings: RecognitionSettings = RecognitionSettings(), history: int = 600):
        super().__init__()
        self.settings = settings
        self.ranking: LiveRanking | None = None
        self.history: deque[LiveRanking] = deque(maxlen=history)  # the last rankings (tests, the benchmark)
        self.feature_set: str | None = None
        self.rejection = None  # the recogniser's Rejection (per-class thresholds), None before one is prepared
        self.status = NO_LIBRARY

    def publish(self, rankings) -> None:
        """New rankings, oldest first; listeners hear about the newest only."""
        if not rankings:
            return
        self.history.extend(rankings)
        self.ranking = rankings[-1]
        self.notify("ranking", self.ranking)

    def clear(self) -> None:
        self.ranking = self.rejection = None
        self.history.clear()
        self.notify("ranking", None)

    def set_status(self, text: str) -> None:
        if text != self.status:
            self.status = text
            self.notify("status", text)

    def set_feature_set(self, feature_set: str | None) -> None:
        if feature_set != self.feature_set:
            self.feature_set = feature_set
            self.notify("feature_set", feature_set)


def choose_feature_set(available, preferred: str | None = None) -> str | None:
    """``preferred`` when the library has it, else the first of :data:`FEATURE_PREFERENCE` it has."""
    available = list(available)
    if preferred in available:
        return preferred
    return next((fs for fs in FEATURE_PREFERENCE if fs in available), None)


def prepare(collection, library_rate: float, device_rate: float, sensors,
            settings: RecognitionSettings, reject: bool = True) -> LiveRecognizer:
    """Worker: a :class:`LiveRecognizer` for a library's feature collection and the connected device.

    ``reject``: calibrate its "nothing known" thresholds on held-out demo performers
    (:func:`~app.state.capture.heldout.calibrate_on_demo`; seconds of work, the same every time for the same
    library and units); False: every ranking names its top class.
    """
    import numpy as np

    from app.core.dtw.excerpt.spring import StreamingMatcher
    from app.state.capture.heldout import RATE, calibrate_on_demo

    recognizer = LiveRecognizer(collection, library_rate, device_rate, sensors, settings)
    d = recognizer.matcher.d  # compile (or load from the cache) the matcher here, not in the first step
    StreamingMatcher([np.zeros((2, d))], ["warm-up"], history=2).push(np.zeros((1, d)))
    if reject:
        labels = {r.label or r.name for r in collection.records}
        recognizer.rejection = calibrate_on_demo(
            lambda: LiveRecognizer(collection, library_rate, RATE, recognizer.sensors, settings), labels)
    return recognizer


def recognize_step(recognizer: LiveRecognizer, buffer) -> list[LiveRanking]:
    """Worker: feed the samples of ``buffer`` (a :class:`~app.io.mtx.buffer.SampleBuffer`) not fed yet.

    Reads the buffer's newest ``window`` seconds (a few hundred samples, a
    copy of tens of kilobytes) and feeds those after the last one fed: after a
    stall longer than the window, older samples could not change the ranking
    of the window any more.
    """
    wanted = int((recognizer.settings.window_s + recognizer.settings.step_s) * recognizer.device_rate) + 1
    block = buffer.snapshot(last=wanted)
    return recognizer.feed_block(block) if block.n_samples else []
