"""Offline, streamed and live features are one pipeline: on the same samples they agree.

The three consumers of :mod:`app.core.features.pipeline` differ only in their
filter: the live plots show the per-sample features unfiltered (delay 0), the
library's offline sequence runs the anti-aliasing low-pass forwards and
backwards (zero phase, delay 0), the live recogniser's stream runs it forwards
only, which delays slow features by the filter's group delay at 0 Hz
(``StreamFeatures.delay``: 33 ms for the 12 Hz corner at 100 Hz).

The input makes every feature column a ramp (or a constant) in time, the one
kind of signal a unit-gain LTI filter passes exactly: the zero-phase filter
returns it unchanged and the causal one returns it shifted by exactly its
delay once its start-up transient has died away (after ~0.3 s; frames in the
first and last 1.5 s, near the zero-phase filter's padded edges, are left
out).  Linear interpolation onto the library's times is exact on ramps too,
so the only tolerances left are the library's float32 storage (offline) and
float64 rounding (streamed; a 1 ms error in the delay would show as 2e-4 here).
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from app.core.features.pipeline import feature_matrix, retrieval_features
from app.core.features.stream import StreamFeatures
from app.core.inertial import InertialRecording, SensorTrack
from app.core.motion import Provenance
from app.core.placements import PAPER_SENSORS
from app.core.virtual_sensors import GRAVITY
from app.io.mtx.samples import SampleBlock
from app.state.capture.live_signals import live_signals

DEVICE_RATE, LIBRARY_RATE, SECONDS = 100.0, 30.0, 8.0
FLOAT32 = 2e-5  # the library stores float32: |values| <= 25 here, so ~25 * 6e-8 per value, plus headroom
FLOAT64 = 1e-9  # the stream computes in float64


def _samples(feature_set):
    """(counter, acc (n, 5, 3) m/s², quat (n, 5, 4)) whose ``feature_set`` columns are ramps in time."""
    n = int(SECONDS * DEVICE_RATE)
    t = np.arange(n) / DEVICE_RATE
    acc, quat = np.empty((n, 5, 3)), np.empty((n, 5, 4))
    for k in range(5):
        # each unit tilts at its own constant rate about global y, staying within (0, π/2): θ = π/2 - tilt,
        # a ramp, and the y axis stays horizontal (φ = π/2, a constant)
        tilt = 0.1 + (0.05 + 0.03 * k) * t
        rot = Rotation.from_euler("y", -tilt[:, None])
        quat[:, k] = rot.as_quat(scalar_first=True)
        if feature_set == "a":  # v_a is the acceleration itself: make each axis a ramp
            acc[:, k] = np.array([1.0 + k, -2.0, 9.0])[None, :] + np.outer(t, [0.5 * k - 1.0, 0.7, -0.3 * k])
        else:  # at rest: â = ĝ, both pitch ramps
            acc[:, k] = rot.inv().apply(GRAVITY)
    return np.arange(n), acc, quat


def _recording(acc, quat):
    tracks = tuple(SensorTrack(name, acc=acc[:, k], gyr=np.zeros_like(acc[:, k]), mag=np.full_like(acc[:, k], np.nan),
                               quat=quat[:, k]) for k, name in enumerate(PAPER_SENSORS))
    return InertialRecording(tracks, DEVICE_RATE, Provenance("synthetic", "test"))


def _live_columns(feature_set, block):
    """The live plots' values as feature columns (radians, sensor-major [pitch, roll]) at the device samples."""
    live = live_signals(block, DEVICE_RATE)
    if feature_set == "a":
        return live.acc.reshape(len(live.acc), -1)
    pitch, roll = (live.theta_tilde, live.phi_tilde) if feature_set == "ahat" else (live.theta, live.phi)
    return np.radians(np.stack([pitch, roll], axis=2).reshape(len(pitch), -1))


def _at(times, sample_times, columns):
    return np.column_stack([np.interp(times, sample_times, columns[:, j]) for j in range(columns.shape[1])])


@pytest.mark.parametrize("feature_set", ["a", "ahat", "ghat"])
def test_offline_streamed_and_live_features_agree(feature_set):
    counter, acc, quat = _samples(feature_set)
    n = len(counter)
    device_times = counter / DEVICE_RATE
    block = SampleBlock(counter, acc, np.zeros_like(acc), np.full_like(acc, np.nan), quat, np.zeros(n))

    live = _live_columns(feature_set, block)
    offline, gaps = retrieval_features(_recording(acc, quat), feature_set, LIBRARY_RATE)
    stream = StreamFeatures(feature_set, DEVICE_RATE, LIBRARY_RATE)
    streamed = np.vstack([stream.push(counter[i:i + 7], acc[i:i + 7], quat[i:i + 7]) for i in range(0, n, 7)])

    frames = (n - 1) * int(LIBRARY_RATE) // int(DEVICE_RATE) + 1  # library frames at k / 30 s within the take
    assert gaps == 0.0 and offline.shape == streamed.shape == (frames, 15 if feature_set == "a" else 10)
    assert stream.delay == pytest.approx(0.033, abs=5e-4)  # the stated delay of the one-way 12 Hz low-pass
    # live: the unfiltered per-sample features, exactly what the library's pipeline starts from
    assert np.allclose(live, feature_matrix(_recording(acc, quat), feature_set), rtol=0, atol=1e-12)

    frame_times = np.arange(len(offline)) / LIBRARY_RATE
    inner = (frame_times > 1.5) & (frame_times < SECONDS - 1.5)
    # offline (zero phase): the live values at the library's times, no delay
    assert np.abs(offline[inner] - _at(frame_times[inner], device_times, live)).max() < FLOAT32
    # streamed (causal): the same values stream.delay seconds late
    late = _at(frame_times[inner] - stream.delay, device_times, live)
    assert np.abs(streamed[inner] - late).max() < FLOAT64
    assert np.abs(streamed[inner] - offline[inner]).max() > 100 * FLOAT32  # the delay is real: without it they differ
