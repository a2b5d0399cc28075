"""Live recognition without Qt: the newest seconds of a device stream ranked against a motion library.

:class:`LiveRecognizer` turns device samples into the library's feature
sequence at the library's rate (:class:`~app.core.features.stream.StreamFeatures`)
and advances a streaming subsequence-DTW matcher (SPRING,
:class:`~app.core.dtw.excerpt.spring.StreamingMatcher`) by every new frame: bounded
work per sample, whatever the window, and no recomputation of the window at
each step.  Every ``step_s`` of stream time it ranks the library's classes.

The templates are *snippets* of the library's documents: ``snippet_s`` long,
one every ``stride_s`` of each document.  A whole document cannot be the
template: a clip holds standing still before and after the movement (a live
performer moving on does not), and it may be longer than the searched window.
A snippet's best match must lie within the last ``window_s`` seconds (so a
snippet may be performed up to ``window_s / snippet_s`` times slower) and end
within the last ``recent_s`` (0.1 s): the ranking says what is performed
*now*, so a movement that stopped leaves it at the next step instead of
lingering for the whole window.  (Counting matches that end anywhere in the
newest 0.5 s step let the old movement's last match win for up to half a
second after a switch: over 120 switches between the demo performer's
classes 21 took longer than 1 s to reach the top, none with 0.1 s, which also
ranked the performed class first more often, 96 % against 88 % of the steps.)  A class scores its best snippet's cost per
frame; the excerpts are the best snippets themselves (document, where in it,
where in the stream).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.dtw.excerpt.spring import StreamingMatcher
from app.core.features.stream import StreamFeatures
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.settings import sensor_columns
from app.state.capture.rejection import REST, Decision, Rejection


@dataclass(frozen=True)
class RecognitionSettings:
    """Seconds: searched window, ranking period, snippet length and spacing; excerpts listed."""

    window_s: float = 3.0
    step_s: float = 0.5
    snippet_s: float = 0.5  # 1 s snippets needed ~1 s of a new movement, 0.5 s ones about 0.7 s (benchmark)
    stride_s: float = 0.15
    excerpts: int = 5
    recent_s: float = 0.1  # a match must end this close to the newest frame (0.5 s: 21 of 120 switches > 1 s)
    still: float = 0.0  # leave out snippets moving less than this share of their document's liveliest (0: keep all)
    rest: float = 0.1  # snippets moving less than this share: the standing-still reference (0.15+ slows a switch)


@dataclass(frozen=True)
class ExcerptMatch:
    """A library snippet matched in the stream.

    ``document_start_s``/``document_end_s``: where in the document (s);
    ``stream_start_s``/``stream_end_s``: where in the stream, seconds before the ranking's newest frame (<= 0).
    """

    label: str
    document: str
    score: float
    document_start_s: float
    document_end_s: float
    stream_start_s: float
    stream_end_s: float


@dataclass(frozen=True)
class LiveRanking:
    """The ranking at one step.

    Attributes
    ----------
    classes : tuple of (str, float)
        Class label and score (DTW cost per snippet frame), best first.
    excerpts : tuple of ExcerptMatch
    stream_s : float
        Stream time of the newest frame ranked, seconds since recognition started.
    counter : int
        The device's (unwrapped) sample counter at that frame.
    received : float
        ``time.monotonic()`` when the newest device sample used arrived (NaN when unknown).
    decision : Decision or None
        The class named or "nothing known" (None: the recogniser has no rejection thresholds).
    rest : float
        The best cost of the library's standing-still snippets (``RecognitionSettings.rest``; inf: none).
    """

    classes: tuple
    excerpts: tuple
    stream_s: float
    counter: int
    received: float = float("nan")
    decision: Decision | None = None
    rest: float = float("inf")

    @property
    def top(self) -> str | None:
        """The best-ranked class (whether or not it is under its threshold)."""
        return self.classes[0][0] if self.classes else None

    @property
    def named(self) -> str | None:
        """The class this update names: the decision's (None: nothing known), or the top one without thresholds."""
        return self.decision.label if self.decision is not None else self.top


class LiveRecognizer:
    """SPRING over library snippets, fed with device samples, ranked every step.

    Parameters
    ----------
    collection : FeatureCollection
        The library's documents of one feature set (records and (T, d) sequences, the paper's five sensors).
    library_rate, device_rate : float
        Hz.
    sensors : sequence of str
        Body places of the device's units, in bus order (a subset of the paper's five is allowed).
    settings : RecognitionSettings
    rejection : Rejection, optional
        Per-class thresholds (:mod:`app.state.capture.heldout` calibrates them); None: every ranking names its
        top class.

    Raises
    ------
    ValueError
        The library has no documents, or the sensors are not the library's.
    """

    def __init__(self, collection, library_rate: float, device_rate: float, sensors,
                 settings: RecognitionSettings = RecognitionSettings(), rejection: Rejection | None = None):
        if not len(collection):
            raise ValueError(f"the library holds no documents with the {collection.feature_set} features")
        # units on places the library has no features of (not one of the paper's five) are left out
        self.units = [k for k, s in enumerate(sensors) if s in PAPER_SENSORS]
        if not self.units:
            raise ValueError(f"none of the units ({', '.join(sensors) or 'none'}) is on a body place the library "
                             f"knows ({', '.join(PAPER_SENSORS)}); set the body places")
        self.sensors = [sensors[k] for k in self.units]
        rest_label = REST if settings.rest > 0 else None
        columns = sensor_columns(collection.feature_set, self.sensors)
        self.feature_set, self.settings, self.rejection = collection.feature_set, settings, rejection
        self.library_rate, self.device_rate = float(library_rate), float(device_rate)
        self.window = max(1, int(round(settings.window_s * self.library_rate)))
        self.step = max(1, int(round(settings.step_s * self.library_rate)))
        self.recent = max(1, min(self.step, int(round(settings.recent_s * self.library_rate))))
        length = max(2, int(round(settings.snippet_s * self.library_rate)))
        stride = max(1, int(round(settings.stride_s * self.library_rate)))
        templates, labels, self.snippets = [], [], []  # snippets: (record, first frame, frames)
        for record, sequence in zip(collection.records, collection.sequences):
            n = len(sequence)
            pieces = [(first, np.asarray(sequence[first:first + length], dtype=np.float64)[:, columns])
                      for first in range(0, max(1, n - length + 1), stride)]
            motion = np.array([piece.std(axis=0).sum() for _first, piece in pieces])
            for (first, piece), moving in zip(pieces, motion):
                if moving < settings.still * motion.max():
                    continue  # standing still, as clips begin and end: every class has it, it tells none apart
                templates.append(piece)
                labels.append(rest_label if moving < settings.rest * motion.max() else record.label or record.name)
                self.snippets.append((record, first, len(piece)))
        self.matcher = StreamingMatcher(templates, labels, history=self.window)
        self.features = StreamFeatures(self.feature_set, self.device_rate, self.library_rate)
        self.last_counter: int | None = None
        self._first_counter: int | None = None

    @property
    def template_rows(self) -> int:
        """Frames of all snippets: the matcher's work per stream frame is this times the feature width."""
        return int(self.matcher.lengths.sum())

    def feed(self, counter, acc, quat, received=None) -> list[LiveRanking]:
        """Add device samples (counter (n,), acc (n, D, 3), quat (n, D, 4)); returns the rankings of the steps
        completed by them, oldest first (several when the caller fell behind, none within a step)."""
        counter = np.asarray(counter, dtype=np.int64)
        if not len(counter):
            return []
        if self._first_counter is None:
            self._first_counter = int(counter[0])
        self.last_counter = int(counter[-1])
        arrived = float(received[-1]) if received is not None and len(received) else float("nan")
        frames = self.features.push(counter, np.asarray(acc)[:, self.units], np.asarray(quat)[:, self.units])
        return self.feed_frames(frames, arrived)

    def feed_frames(self, frames, received: float = float("nan")) -> list[LiveRanking]:
        """Add feature frames (m, d) at the library rate (a recording's own features, say); rankings as :meth:`feed`."""
        frames = np.asarray(frames, dtype=np.float64)
        if self._first_counter is None:
            self._first_counter = 0
        rankings = []
        while len(frames):
            take = self.step - self.matcher.samples % self.step
            self.matcher.push(frames[:take])
            frames = frames[take:]
            if self.matcher.samples % self.step == 0:
                rankings.append(self.ranking(received))
        return rankings

    def feed_block(self, block) -> list[LiveRanking]:
        """:meth:`feed` with the samples of a :class:`~app.io.mtx.samples.SampleBlock` not fed yet."""
        keep = block.counter > self.last_counter if self.last_counter is not None else slice(None)
        return self.feed(block.counter[keep], block.acc[keep], block.quat[keep], block.received[keep])

    def ranking(self, received: float = float("nan")) -> LiveRanking:
        """The classes and excerpts of the stream so far (matches in the window, ending in the newest step)."""
        matcher, rate = self.matcher, self.library_rate
        scores, starts, ends = matcher.best_matches(self.window, recent=self.recent)
        ranked = matcher.rank_classes(scores, starts, ends)
        rest = next((r.score for r in ranked if r.label == REST), float("inf"))
        ranked = [r for r in ranked if r.label != REST]
        excerpts = []
        for k in [k for k in np.argsort(scores, kind="stable") if matcher.labels[k] != REST][:self.settings.excerpts]:
            if not np.isfinite(scores[k]):
                break
            record, first, frames = self.snippets[k]
            excerpts.append(ExcerptMatch(record.label or record.name, record.name, float(scores[k]), first / rate,
                                         (first + frames) / rate, (starts[k] - matcher.samples + 1) / rate,
                                         (ends[k] - matcher.samples + 1) / rate))
        stream_s = (matcher.samples - 1) / rate
        counter = (self._first_counter or 0) + int(round(stream_s * self.device_rate))
        classes = tuple((r.label, r.score) for r in ranked)
        decision = self.rejection.decide(classes, rest) if self.rejection is not None else None
        return LiveRanking(classes, tuple(excerpts), stream_s, counter, received, decision, rest)
