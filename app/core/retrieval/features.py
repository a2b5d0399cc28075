"""Feature sequences for retrieval: gap-free, at the library's common rate.

A motion library compares recordings made at different rates (HDM05 mocap at
120 Hz, Xsens at 100 Hz, DOT at 60 Hz), so every feature sequence is brought to
one rate before DTW.  The default, :data:`LIBRARY_RATE` = 30 Hz, is a trade-off:

* DTW costs ``n * m`` cells, so 30 Hz instead of 120 Hz makes every comparison
  16 times cheaper (the library and the query both shrink by 4);
* the features describe limb directions and accelerations of whole-body motion,
  whose content lies well below the 15 Hz Nyquist limit of 30 Hz (the virtual
  sensors are already Savitzky-Golay smoothed, the MTx accelerometer's 30 Hz
  bandwidth is mostly noise above ~10 Hz for human motion); motion retrieval on
  HDM05 commonly works on 30 Hz (a quarter of the capture rate).

Before going down in rate the features are low-passed (zero-phase 4th-order
Butterworth at 0.4 x the new rate, i.e. 12 Hz for 30 Hz), so noise above the new
Nyquist frequency does not alias into the band that is kept.  DTW does not accept
gaps, so NaN frames (marker dropouts) are filled by linear interpolation over
time first, and the filled fraction is reported.
"""

from __future__ import annotations

import numpy as np

from app.core import resample
from app.core.features import feature_matrix
from app.core.inertial import InertialRecording

LIBRARY_RATE = 30.0
"""Default common rate of a motion library, Hz (see the module docstring for why)."""

_CUTOFF_OF_NEW_RATE = 0.4  # low-pass corner as a fraction of the target rate (0.8 x its Nyquist)


def fill_gaps(values: np.ndarray) -> tuple[np.ndarray, float]:
    """Linear interpolation over NaN entries, per column, over time.

    Parameters
    ----------
    values : (T, d) float

    Returns
    -------
    filled : (T, d) float64
        Ends are held at the first/last valid value.
    fraction : float
        Share of frames that had at least one NaN (0..1).

    Raises
    ------
    ValueError
        A column has no valid value at all.
    """
    out = np.array(values, dtype=float)
    bad_rows = ~np.isfinite(out).all(axis=1)
    if not bad_rows.any():
        return out, 0.0
    t = np.arange(len(out))
    for j in range(out.shape[1]):
        ok = np.isfinite(out[:, j])
        if not ok.any():
            raise ValueError(f"feature column {j} has no valid value (the sensor is missing throughout)")
        if not ok.all():
            out[:, j] = np.interp(t, t[ok], out[ok, j])
    return out, float(bad_rows.mean())


def to_rate(values: np.ndarray, rate_in: float, rate_out: float) -> np.ndarray:
    """Resample gap-free features (T, d) from ``rate_in`` to ``rate_out`` Hz.

    Going down in rate, a zero-phase low-pass at ``0.4 * rate_out`` Hz comes
    first (anti-aliasing); then linear interpolation onto ``k / rate_out`` s.

    Returns
    -------
    (T', d) float64, ``T' = floor((T - 1) * rate_out / rate_in) + 1``.
    """
    values = np.asarray(values, dtype=float)
    if rate_out == rate_in:
        return values.copy()
    if rate_out < rate_in and len(values) > 1:
        from scipy import signal  # ~1 s to import: on first use, not at window start-up

        sos = signal.butter(4, _CUTOFF_OF_NEW_RATE * rate_out, fs=rate_in, output="sos")
        # sosfiltfilt's default padding needs more frames than very short clips have
        pad = min(len(values) - 1, 3 * (2 * len(sos) + 1))
        values = signal.sosfiltfilt(sos, values, axis=0, padlen=pad)
    return resample.linear(values, rate_in, rate_out)


def retrieval_features(recording: InertialRecording, feature_set: str,
                       rate: float = LIBRARY_RATE) -> tuple[np.ndarray, float]:
    """The feature sequence of ``recording`` as the library stores it.

    Parameters
    ----------
    recording : InertialRecording
        Real or virtual sensors with the paper's five body places.
    feature_set : {"a", "ahat", "ghat"}
    rate : float
        Target rate in Hz.

    Returns
    -------
    features : (T', d) float32
        Gap-free, at ``rate``.
    gap_fraction : float
        Share of the recording's frames that were interpolated.
    """
    values, gaps = fill_gaps(feature_matrix(recording, feature_set))
    return np.ascontiguousarray(to_rate(values, recording.rate, rate), dtype=np.float32), gaps
