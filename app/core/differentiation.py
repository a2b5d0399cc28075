"""Noise-robust differentiation of sampled trajectories with gaps.

Virtual sensors need the second derivative of a marker-derived position
(Sect. 3.1 of the paper).  Plain finite differences amplify marker jitter with
the square of the frequency (1 mm of noise at 120 Hz becomes metres per second
squared), so we use a Savitzky-Golay filter from :func:`scipy.signal.savgol_filter`:
a local least-squares polynomial fit whose analytic derivative is taken.

Choice and parameters (defaults of :class:`SavitzkyGolay`):

* polynomial order 4 over a window of ``window_s`` = 0.15 s (19 frames at
  120 Hz, 15 at 100 Hz; always odd).  For the second derivative its gain is
  0.98 at 4 Hz, 0.93 at 6 Hz and falls to 0.71 (-3 dB) near 9 Hz, so the 0-6 Hz band
  in which human limb motion carries its power passes and marker jitter above
  it is removed.  Measured on the demo take against its ground truth (all five
  sensors, RMS error of the global acceleration): 0.93 m/s² noise-free, 1.06
  with 0.5 mm and 1.39 with 1 mm of marker noise, better on all three than
  0.1 s / order 3 (1.33, 1.39, 1.52) or 0.2 s / order 4 (1.43, 1.46, 1.52);
* each contiguous run of valid samples is filtered on its own, so a gap never
  leaks into its neighbours; runs shorter than a window stay NaN, and half a
  window next to a gap is set to NaN because the edge fit there is
  extrapolation.  A gap therefore stays a gap, slightly widened, and never
  becomes a spike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.resample import valid_runs


@dataclass(frozen=True)
class SavitzkyGolay:
    """Savitzky-Golay smoothing differentiator.

    Parameters
    ----------
    window_s : float
        Window length in seconds (rounded to an odd number of samples, at
        least ``polyorder + 2``).
    polyorder : int
        Order of the local polynomial (>= 2 for second derivatives).
    """

    window_s: float = 0.15
    polyorder: int = 4

    def window(self, rate: float) -> int:
        """Odd window length in samples at ``rate`` Hz."""
        n = int(round(self.window_s * rate))
        n = max(n, self.polyorder + 2)
        return n if n % 2 == 1 else n + 1

    def apply(self, values: np.ndarray, rate: float, deriv: int = 0) -> np.ndarray:
        """Smooth or differentiate ``values`` along axis 0.

        Parameters
        ----------
        values : (T, ...) float
            Signal with NaN gaps (a row with any NaN counts as a gap).
        rate : float
            Sampling rate in Hz.
        deriv : int
            0 smooths, 1 gives d/dt (units per second), 2 gives d²/dt².

        Returns
        -------
        (T, ...) float
            Same shape, NaN in gaps and half a window next to them.
        """
        values = np.asarray(values, dtype=float)
        flat = values.reshape(values.shape[0], -1)
        out = np.full_like(flat, np.nan)
        from scipy.signal import savgol_filter  # ~1 s to import: on first use, not at window start-up

        win = self.window(rate)
        half = win // 2
        n = flat.shape[0]
        valid = np.isfinite(flat).all(axis=1)
        for start, stop in valid_runs(valid):
            if stop - start < win:
                continue
            seg = savgol_filter(flat[start:stop], win, self.polyorder, deriv=deriv,
                                delta=1.0 / rate, axis=0, mode="interp")
            # Trust the edge fit only at the true ends of the recording.
            lo = 0 if start == 0 else half
            hi = (stop - start) if stop == n else (stop - start - half)
            if hi > lo:
                out[start + lo:start + hi] = seg[lo:hi]
        return out.reshape(values.shape)
