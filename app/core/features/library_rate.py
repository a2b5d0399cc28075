"""The library's common rate and the anti-aliasing low-pass that gets features there.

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

Before going down in rate the features are low-passed (4th-order Butterworth at
:data:`CUTOFF_OF_NEW_RATE` x the new rate, i.e. 12 Hz for 30 Hz), so noise above
the new Nyquist frequency does not alias into the band that is kept.  The one
filter design (:func:`anti_alias_filter`) serves both ways of running it: a
whole recording forwards and backwards (:func:`to_rate`, zero phase), a live
stream forwards only (:class:`~app.core.features.stream.StreamFeatures`,
delayed by :func:`dc_group_delay`).
"""

from __future__ import annotations

import numpy as np

from app.core import resample

LIBRARY_RATE = 30.0
"""Default common rate of a motion library, Hz (see the module docstring for why)."""

CUTOFF_OF_NEW_RATE = 0.4
"""Low-pass corner as a fraction of the target rate (0.8 x its Nyquist frequency)."""


def anti_alias_filter(rate_in: float, rate_out: float) -> np.ndarray | None:
    """The low-pass run before going from ``rate_in`` down to ``rate_out`` Hz.

    Returns
    -------
    (sections, 6) float or None
        Second-order sections of a 4th-order Butterworth with its corner at
        ``CUTOFF_OF_NEW_RATE * rate_out`` Hz; None when the rate does not go down
        (nothing can alias).
    """
    if not rate_out < rate_in:
        return None
    from scipy import signal  # ~1 s to import: on first use, not at window start-up

    return signal.butter(4, CUTOFF_OF_NEW_RATE * rate_out, fs=rate_in, output="sos")


def dc_group_delay(sos: np.ndarray | None, rate: float) -> float:
    """Delay of slow signals through ``sos`` run forwards at ``rate`` Hz, seconds.

    The group delay at 0 Hz, ``Σ_k k h[k] / Σ_k h[k]``: a ramp comes out shifted
    by exactly this once the start-up transient has died away (about 35 ms for
    the 12 Hz corner at 100 Hz).  0 for no filter.
    """
    if sos is None:
        return 0.0
    samples = 0.0
    for section in np.asarray(sos, dtype=float):
        b, a = section[:3], section[3:]
        k = np.arange(3)
        samples += (k @ b) / b.sum() - (k @ a) / a.sum()
    return float(samples / rate)


def to_rate(values: np.ndarray, rate_in: float, rate_out: float) -> np.ndarray:
    """Resample gap-free features of a whole recording from ``rate_in`` to ``rate_out`` Hz.

    Going down in rate, :func:`anti_alias_filter` runs forwards and backwards
    first (zero phase: no delay); then linear interpolation onto ``k / rate_out`` s.

    Parameters
    ----------
    values : (T, d) float
        Gap-free (see :func:`~app.core.features.pipeline.fill_gaps`), at ``rate_in``.

    Returns
    -------
    (T', d) float64, ``T' = floor((T - 1) * rate_out / rate_in) + 1``.
    """
    values = np.asarray(values, dtype=float)
    if rate_out == rate_in:
        return values.copy()
    sos = anti_alias_filter(rate_in, rate_out)
    if sos is not None and len(values) > 1:
        from scipy import signal

        # sosfiltfilt's default padding needs more frames than very short clips have
        pad = min(len(values) - 1, 3 * (2 * len(sos) + 1))
        values = signal.sosfiltfilt(sos, values, axis=0, padlen=pad)
    return resample.linear(values, rate_in, rate_out)
