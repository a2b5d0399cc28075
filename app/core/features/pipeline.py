"""The feature pipeline: device samples -> the paper's features -> gap-free library sequences.

One computation, three consumers:

1. :func:`sample_features` -- the paper's features of every sample of D sensors
   (v_a, or pitch/roll of â or ĝ through :mod:`app.core.features.pitch_roll`).
   A whole recording (:func:`feature_matrix`), a block of live device samples
   (:class:`~app.core.features.stream.StreamFeatures`) and the live plots
   (:func:`app.state.capture.live_signals.live_signals`) all call it.
2. Gaps: DTW accepts none, so NaN frames (marker dropouts, a zero acceleration)
   are filled -- over the whole recording by linear interpolation
   (:func:`fill_gaps`), in a stream by holding the previous sample.
3. The anti-aliasing low-pass and resampling to the library rate
   (:mod:`app.core.features.library_rate`): zero phase for a whole recording
   (:func:`retrieval_features`), causal for a stream.  That filter is the only
   difference between the offline and the streamed sequence.

The same functions serve real recordings and virtual sensors, because both are
:class:`~app.core.inertial.InertialRecording` objects.
"""

from __future__ import annotations

import numpy as np

from app.core.features.library_rate import LIBRARY_RATE, to_rate
from app.core.features.pitch_roll import acceleration_direction, gravity_direction, pitch_roll
from app.core.features.sets import check_feature_set
from app.core.inertial import InertialRecording
from app.core.placements import PAPER_SENSORS


def sample_features(feature_set: str, acc: np.ndarray, quat: np.ndarray | None = None) -> np.ndarray:
    """The paper's features of every sample of D sensors.

    Parameters
    ----------
    feature_set : {"a", "ahat", "ghat"}
    acc : (..., D, 3) float, m/s², sensor frame
        Local accelerations; any leading axes (frames, usually).
    quat : (..., D, 4) float or None
        Orientations (w, x, y, z), sensor -> global; only read for ``"ghat"``.

    Returns
    -------
    (..., 3 D) float, m/s², for ``"a"``; (..., 2 D) float, radians, for ``"ahat"``/``"ghat"``
        Sensor-major columns as :func:`~app.core.features.sets.feature_names`
        ([pitch, roll] per sensor); NaN where a direction is undefined (a zero
        or missing acceleration, a missing orientation).
    """
    check_feature_set(feature_set)
    acc = np.asarray(acc, dtype=float)
    lead, sensors = acc.shape[:-2], acc.shape[-2]
    if feature_set == "a":  # explicit widths: reshape cannot infer one when there are no samples
        return acc.reshape(lead + (3 * sensors,)).copy()
    if feature_set == "ahat":
        direction = acceleration_direction(acc)
    else:
        if quat is None:
            raise ValueError("v_ĝ needs orientations (quat)")
        direction = gravity_direction(quat)
    return pitch_roll(direction).reshape(lead + (2 * sensors,))


def feature_matrix(recording: InertialRecording, feature_set: str, order=PAPER_SENSORS) -> np.ndarray:
    """The feature sequence of a recording at its own rate, one row per frame.

    Parameters
    ----------
    recording : InertialRecording
        Must contain every sensor in ``order`` (by body place).
    feature_set : {"a", "ahat", "ghat"}
    order : sequence of str
        Sensors s1..s5; the paper's order by default.

    Returns
    -------
    (T, 15) or (T, 10) float (m/s² or radians; fewer columns for fewer sensors)
        :func:`sample_features` of the stacked tracks; NaN rows where a sensor has a gap.

    Raises
    ------
    KeyError
        A sensor of ``order`` is not in the recording.
    ValueError
        ``"ghat"`` for sensors without orientations, or an unknown set.
    """
    check_feature_set(feature_set)
    missing = [name for name in order if name not in recording.names]
    if missing:
        raise KeyError(f"{recording.provenance.source} has no sensor(s) {missing} "
                       f"(it has {list(recording.names)}); map device ids to body places first")
    tracks = [recording.sensor(name) for name in order]
    quat = None
    if feature_set == "ghat":
        absent = [t.name for t in tracks if not t.has_orientation]
        if absent:
            raise ValueError(f"{recording.provenance.source}: v_ĝ needs orientations, "
                             f"but sensor(s) {absent} have none")
        quat = np.stack([t.quat for t in tracks], axis=1)
    return sample_features(feature_set, np.stack([t.acc for t in tracks], axis=1), quat)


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


def retrieval_features(recording: InertialRecording, feature_set: str,
                       rate: float = LIBRARY_RATE, order=PAPER_SENSORS) -> tuple[np.ndarray, float]:
    """The feature sequence of a whole recording as the library stores it.

    :func:`feature_matrix`, then :func:`fill_gaps`, then the zero-phase
    :func:`~app.core.features.library_rate.to_rate`.

    Parameters
    ----------
    recording : InertialRecording
        Real or virtual sensors with the body places of ``order``.
    feature_set : {"a", "ahat", "ghat"}
    rate : float
        Target rate in Hz.
    order : sequence of str
        The sensors, in column order (the paper's five by default; fewer for
        a query with a subset of sensors).

    Returns
    -------
    features : (T', d) float32
        Gap-free, at ``rate`` (m/s² or radians).
    gap_fraction : float
        Share of the recording's frames that were interpolated.
    """
    values, gaps = fill_gaps(feature_matrix(recording, feature_set, order))
    return np.ascontiguousarray(to_rate(values, recording.rate, rate), dtype=np.float32), gaps
