"""The demo device performs chosen motion classes: class signals, the switch at a sample, the motion= URL option."""

import time

import numpy as np
import pytest

from app.io.mtx.errors import MtxPortError
from app.io.mtx.protocol_xmodalsim import serve
from app.io.mtx.session import MtxSession
from app.io.mtx.signals import class_signals, synthetic_signals
from app.io.mtx.simulator import VirtualDevice


def test_class_signals_keep_only_the_moving_part_of_each_class_in_order():
    squat = class_signals("squat", 100.0, 5)
    both = class_signals(["squat", "punch"], 100.0, 5)
    assert squat.names == both.names and squat.source == "demo performer: squat"
    assert np.array_equal(both.acc[:squat.n_frames], squat.acc)  # the same performer, the same squat first
    still = np.linalg.norm(np.diff(squat.quat[:, 1], axis=0), axis=1)
    assert still[:10].max() > 1e-4  # moving from the first sample: no standing still before it
    with pytest.raises(ValueError, match="unknown motion class 'moonwalk'"):
        class_signals("moonwalk")


def test_perform_switches_the_measured_signals_at_the_next_sample():
    first, second = synthetic_signals(5, 300, seed=1), synthetic_signals(5, 300, seed=2)
    device = VirtualDevice(first, enforce_bandwidth=False)
    with serve(device, power_on=False) as sim:
        with MtxSession(sim.port) as session:
            session.read_device_info()
            session.configure(100.0)  # the defaults: calibrated data and the orientation quaternion
            session.start(collect=False)
            assert session.buffer.wait_for(30, 5.0)
            device.perform(second)
            deadline = time.monotonic() + 5
            while device.switched_at is None and time.monotonic() < deadline:
                time.sleep(0.01)
            switched = device.switched_at
            assert session.buffer.wait_for(session.buffer.stats.samples + 40, 5.0)
            block = session.buffer.snapshot()
    after = np.flatnonzero(block.counter >= switched)
    assert len(after) >= 30 and after[0] > 0
    # from the switch on the device sends the new signals from their start; before it the old ones
    assert np.allclose(block.acc[after[:20]], second.acc[:20], atol=1e-4)
    assert not np.allclose(block.acc[after[0] - 1], second.acc[299], atol=1e-4)
    with pytest.raises(ValueError, match="units"):
        device.perform(synthetic_signals(1, 10))


def test_the_motion_url_option_plays_the_chosen_classes():
    with MtxSession("xmodalsim://demo?sensors=1&motion=walk") as session:
        assert not session.read_device_info().xbus_master
    with pytest.raises(MtxPortError, match="unknown motion class 'moonwalk'"):
        MtxSession("xmodalsim://demo?motion=walk,moonwalk")
