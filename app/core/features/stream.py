"""A library's feature sequence from a live stream, sample by sample.

The library stores features at its own rate
(:data:`~app.core.features.library_rate.LIBRARY_RATE`, 30 Hz), low-passed and
resampled from the recording's rate
(:func:`~app.core.features.pipeline.retrieval_features`).  A live stream cannot
be filtered forwards and backwards (the future has not arrived), so
:class:`StreamFeatures` runs the same pipeline causally: the same per-sample
features (:func:`~app.core.features.pipeline.sample_features`), the same
low-pass (:func:`~app.core.features.library_rate.anti_alias_filter`) run
forwards only with its state carried from one call to the next, then linear
interpolation onto the library's sample times.  The one-way filter delays slow
features by its group delay (:attr:`StreamFeatures.delay`, 33 ms at a 12 Hz
corner and 100 Hz), a small part of the one-second latency budget, and
otherwise matches what the library holds.

Times come from the device's (unwrapped) sample counter, so a dropped sample
is bridged by the interpolation instead of squeezing the time axis.
"""

from __future__ import annotations

import numpy as np

from app.core.features.library_rate import anti_alias_filter, dc_group_delay
from app.core.features.pipeline import sample_features
from app.core.features.sets import check_feature_set


class StreamFeatures:
    """Turns device samples into library-rate feature frames as they arrive.

    Parameters
    ----------
    feature_set : {"a", "ahat", "ghat"}
    device_rate, library_rate : float
        Hz.

    Attributes
    ----------
    delay : float
        Seconds by which the frames lag the zero-phase library features of the
        same samples (the causal filter's group delay at 0 Hz; 0 without a filter).
    frames : int
        Library frames produced so far.
    """

    def __init__(self, feature_set: str, device_rate: float, library_rate: float):
        check_feature_set(feature_set)
        self.feature_set = feature_set
        self.device_rate, self.library_rate = float(device_rate), float(library_rate)
        self._sos = anti_alias_filter(self.device_rate, self.library_rate)
        self.delay = dc_group_delay(self._sos, self.device_rate)
        self._zi = None
        self._last = None  # (time s, filtered row) of the newest device sample
        self._raw = None  # its unfiltered row (what a NaN entry is held at)
        self._t0 = None  # time of the first device sample: library frame k is at t0 + k / library_rate
        self.frames = 0

    def push(self, counter: np.ndarray, acc: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Add device samples; returns the library frames whose time has now passed.

        Parameters
        ----------
        counter : (n,) int
            Unwrapped sample counters (increasing), in device samples.
        acc : (n, D, 3) float, m/s², sensor frame
        quat : (n, D, 4) float, (w, x, y, z) sensor -> global

        Returns
        -------
        (m, d) float
            Frame k at ``t0 + k / library_rate`` s (``t0``: the first sample's time),
            columns as the library's.
        """
        rows = sample_features(self.feature_set, acc, quat)
        if not len(rows):
            return np.zeros((0, rows.shape[1]))
        rows = self._hold_gaps(rows)
        self._raw = rows[-1].copy()
        if self._sos is not None:
            from scipy import signal
            if self._zi is None:  # start at rest on the first value (no step response)
                self._zi = signal.sosfilt_zi(self._sos)[:, :, None] * rows[0][None, None, :]
            rows, self._zi = signal.sosfilt(self._sos, rows, axis=0, zi=self._zi)
        times = np.asarray(counter, dtype=float) / self.device_rate
        if self._t0 is None:
            self._t0 = float(times[0])
        if self._last is not None:
            times = np.concatenate([[self._last[0]], times])
            rows = np.vstack([self._last[1][None, :], rows])
        self._last = (float(times[-1]), rows[-1].copy())
        end = int(np.floor((times[-1] - self._t0) * self.library_rate + 1e-9))
        wanted = self._t0 + np.arange(self.frames, end + 1) / self.library_rate
        self.frames = max(self.frames, end + 1)
        if not len(wanted):
            return np.zeros((0, rows.shape[1]))
        return np.column_stack([np.interp(wanted, times, rows[:, j]) for j in range(rows.shape[1])])

    def _hold_gaps(self, rows: np.ndarray) -> np.ndarray:
        """NaN entries (an undefined direction) take the previous sample's value (0 before any)."""
        bad = ~np.isfinite(rows)
        if not bad.any():
            return rows
        rows = rows.copy()
        previous = self._raw if self._raw is not None else np.zeros(rows.shape[1])
        for i in range(len(rows)):  # rare (a free-falling unit): a plain loop is clear and fast enough
            rows[i] = np.where(bad[i], previous, rows[i])
            previous = rows[i]
        return rows
