"""A library's feature sequence from a live stream, sample by sample.

The library stores features at its own rate (:data:`~app.core.retrieval.features.LIBRARY_RATE`,
30 Hz), low-passed and resampled from the recording's rate
(:func:`~app.core.retrieval.features.retrieval_features`).  A live stream
cannot be filtered forwards and backwards (the future has not arrived), so
:class:`StreamFeatures` does the same steps causally: the paper's features of
every device sample (:func:`~app.core.features.pitch_roll` of â or ĝ, or the
local accelerations), the same 4th-order Butterworth low-pass run forwards
only (its state carried from one call to the next), then linear interpolation
onto the library's sample times.  The one-way filter delays the features by its
group delay (about 25 ms at a 12 Hz corner), a small part of the one-second
latency budget, and otherwise matches what the library holds.

Times come from the device's (unwrapped) sample counter, so a dropped sample
is bridged by the interpolation instead of squeezing the time axis.
"""

from __future__ import annotations

import numpy as np

from app.core import rotations
from app.core.features import FEATURE_SETS, UP, pitch_roll
from app.core.retrieval.features import _CUTOFF_OF_NEW_RATE

def sample_features(feature_set: str, acc: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """Per-sample features of D sensors, the columns of :func:`~app.core.features.feature_matrix`.

    Parameters
    ----------
    acc : (n, D, 3) float, m/s², sensor frame
    quat : (n, D, 4) float, (w, x, y, z) sensor -> global (only read for ``"ghat"``)

    Returns
    -------
    (n, 3 D) for ``"a"``, (n, 2 D) [pitch, roll per sensor, radians] for ``"ahat"``/``"ghat"``; NaN
    where the direction is undefined (a zero acceleration).
    """
    acc = np.asarray(acc, dtype=float)
    n, d = acc.shape[:2]
    if feature_set == "a":
        return acc.reshape(n, 3 * d)
    if feature_set == "ahat":
        norm = np.linalg.norm(acc, axis=2, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = np.where(norm > 0, acc / norm, np.nan).reshape(-1, 3)
    else:
        direction = rotations.rotate_inverse(np.asarray(quat, dtype=float).reshape(-1, 4), UP)
    pitch, roll = pitch_roll(direction)
    return np.stack([pitch.reshape(n, d), roll.reshape(n, d)], axis=2).reshape(n, 2 * d)


class StreamFeatures:
    """Turns device samples into library-rate feature frames as they arrive.

    Parameters
    ----------
    feature_set : {"a", "ahat", "ghat"}
    device_rate, library_rate : float
        Hz.
    """

    def __init__(self, feature_set: str, device_rate: float, library_rate: float):
        if feature_set not in FEATURE_SETS:
            raise ValueError(f"unknown feature set {feature_set!r}; choose one of {sorted(FEATURE_SETS)}")
        self.feature_set = feature_set
        self.device_rate, self.library_rate = float(device_rate), float(library_rate)
        self._sos = None
        if self.library_rate < self.device_rate:  # the library's anti-aliasing low-pass, run forwards only
            from scipy import signal
            self._sos = signal.butter(4, _CUTOFF_OF_NEW_RATE * self.library_rate, fs=self.device_rate,
                                      output="sos")
        self._zi = None
        self._last = None  # (time s, filtered row) of the newest device sample
        self._raw = None  # its unfiltered row (what a NaN entry is held at)
        self._t0 = None  # time of the first device sample: library frame k is at t0 + k / library_rate
        self.frames = 0  # library frames produced so far

    def push(self, counter: np.ndarray, acc: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Add device samples; returns the library frames (m, d) whose time has now passed.

        Parameters
        ----------
        counter : (n,) int
            Unwrapped sample counters (increasing).
        acc, quat : (n, D, 3), (n, D, 4)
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
