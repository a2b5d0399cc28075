"""Streaming library features: the same per-sample features, a causal low-pass, library-rate frames."""

import numpy as np
import pytest
from scipy import signal

from app.core.features.library_rate import CUTOFF_OF_NEW_RATE
from app.core.features.pipeline import feature_matrix, sample_features
from app.core.features.stream import StreamFeatures
from app.io.mtx.signals import synthetic_signals


def _recording_columns(signals, feature_set):
    """What the library's feature_matrix gives for the same units (the reference)."""
    from app.core.inertial import InertialRecording, SensorTrack
    from app.core.motion import Provenance
    tracks = tuple(SensorTrack(name, signals.acc[:, k], signals.gyr[:, k], signals.mag[:, k], signals.quat[:, k])
                   for k, name in enumerate(signals.names))
    recording = InertialRecording(tracks, signals.rate, Provenance("test", "synthetic"))
    return feature_matrix(recording, feature_set, signals.names)


@pytest.mark.parametrize("feature_set", ["a", "ahat", "ghat"])
def test_per_sample_features_are_the_librarys_columns(feature_set):
    signals = synthetic_signals(5, 200)
    mine = sample_features(feature_set, signals.acc, signals.quat)
    assert np.allclose(mine, _recording_columns(signals, feature_set), atol=1e-12)


@pytest.mark.parametrize("feature_set", ["ahat", "ghat"])
def test_frames_are_the_causal_low_pass_resampled_whatever_the_chunks(feature_set):
    signals = synthetic_signals(5, 600, rate=100.0)
    rows = sample_features(feature_set, signals.acc, signals.quat)
    sos = signal.butter(4, CUTOFF_OF_NEW_RATE * 30.0, fs=100.0, output="sos")
    filtered, _ = signal.sosfilt(sos, rows, axis=0, zi=signal.sosfilt_zi(sos)[:, :, None] * rows[0])
    times = np.arange(600) / 100.0
    wanted = np.arange(int(np.floor(5.99 * 30)) + 1) / 30.0
    reference = np.column_stack([np.interp(wanted, times, filtered[:, j]) for j in range(rows.shape[1])])
    counter = 7000 + np.arange(600)
    for cuts in ([], [1, 2, 3, 250, 251, 599], list(range(7, 600, 13))):
        stream = StreamFeatures(feature_set, 100.0, 30.0)
        parts = [stream.push(c, a, q) for c, a, q in zip(np.split(counter, cuts), np.split(signals.acc, cuts),
                                                         np.split(signals.quat, cuts))]
        frames = np.vstack(parts)
        assert frames.shape == reference.shape and np.allclose(frames, reference, atol=1e-9)


def test_a_dropped_sample_is_bridged_on_the_time_axis():
    signals = synthetic_signals(1, 101, rate=100.0)
    keep = np.r_[0:40, 45:101]  # five samples lost on the way
    stream = StreamFeatures("a", 100.0, 100.0)  # no resampling: frames on the device times
    frames = stream.push(np.arange(101)[keep], signals.acc[keep], signals.quat[keep])
    assert len(frames) == 101  # the lost times are interpolated, not squeezed out
    assert np.allclose(frames[keep], signals.acc[keep, 0])
