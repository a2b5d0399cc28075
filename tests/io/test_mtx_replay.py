"""Buffer and counters, raw logs and their replay report, and the replay / export-sensors commands."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.io.errors import MotionFileError
from app.io.mtx.buffer import SampleBuffer
from app.io.mtx.faults import FaultPlan
from app.io.mtx.rawlog import RawLogWriter
from app.io.mtx.replay import replay_log
from app.io.mtx.samples import CounterUnwrapper
from app.io.mtx.signals import synthetic_signals
from app.io.mtx.simulator import VirtualDevice
from app.io.xbus import messages as xm
from app.io.xbus.configuration import encode_configuration
from app.io.xbus.mtdata import decode_mtdata
from app.io.xbus.parser import XbusParser
from app.io.xsens.trial import read_xsens_trial
from app.main import main


def test_counter_unwrapping_across_the_wrap_and_gaps():
    unwrap = CounterUnwrapper()
    a = unwrap.unwrap(np.array([65533, 65534, 65535], dtype=np.uint16))
    b = unwrap.unwrap(np.array([1, 2, 5], dtype=np.uint16))  # 0 missing, then 3 and 4
    np.testing.assert_array_equal(np.r_[a, b], [65533, 65534, 65535, 65537, 65538, 65541])
    assert unwrap.dropped == 3 and unwrap.gaps == [(65535, 1), (65538, 2)]


def streamed(n_sensors: int, n: int, faults=FaultPlan()) -> tuple[VirtualDevice, bytes]:
    """Configuration payload and the wire bytes of n samples, with faults applied."""
    device = VirtualDevice(synthetic_signals(n_sensors, 200), baudrate=921600)
    for k in ([1, 2, 3, 4, 5][:n_sensors] if n_sensors > 1 else [0xFF]):
        device.handle(XbusParser().feed(xm.set_output_mode(0x0006, k))[0], 0.0)
        settings = 0 if n_sensors > 1 else 1
        device.handle(XbusParser().feed(xm.set_output_settings(settings, k))[0], 0.0)
    device.handle(XbusParser().feed(xm.go_to_measurement())[0], 0.0)
    frames = [faults.sample_frame(i, f) for i, (_, f) in enumerate(device.due_samples(n / 100.0 + 1e-9))]
    return device, b"".join(frames)


def test_buffer_snapshot_and_drain_while_a_thread_appends():
    device, wire = streamed(5, 400)
    payloads = [m.payload for m in XbusParser().feed(wire)]
    layout = device.layout()
    buffer = SampleBuffer(5, keep=50)
    drained, snapshots = [], []

    def produce():
        for i in range(0, 400, 7):
            buffer.append_batch(decode_mtdata(payloads[i:i + 7], layout))

    thread = threading.Thread(target=produce)
    thread.start()
    while thread.is_alive():
        drained.append(buffer.drain())
        snapshots.append(buffer.snapshot(20))
    thread.join()
    drained.append(buffer.drain())
    counters = np.concatenate([d.counter for d in drained])
    np.testing.assert_array_equal(counters, np.arange(400))  # every sample once, in order
    assert all(s.n_samples <= 20 and np.all(np.diff(s.counter) == 1) for s in snapshots)
    assert buffer.snapshot().n_samples >= 50 and buffer.stats.samples == 400


@pytest.mark.parametrize("n_sensors", [1, 5])
def test_replay_reports_dropped_and_corrupted_frames_and_keeps_the_rest(tmp_path, n_sensors):
    faults = FaultPlan(corrupt_samples=frozenset({3, 50}), lose_samples=frozenset({10, 11, 12}))
    device, wire = streamed(n_sensors, 120, faults)
    log = tmp_path / "take.xbus"
    with RawLogWriter(log, encode_configuration(device.configuration())) as writer:
        writer.write(wire[:1000])
        writer.write(wire[1000:-7])  # cut inside the last frame, as a killed recorder leaves it
    result = replay_log(log)
    report = result.report
    assert report.samples == 120 - 5 - 1 and report.dropped == 5
    assert [n for _, n in report.gaps] == [1, 3, 1]
    assert report.checksum_errors >= 2 and report.unfinished_bytes > 0
    lines = "\n".join(report.lines())
    assert "dropped samples (by sample counter): 5" in lines and "the recording was cut" in lines
    track = result.recording.sensors[0]
    assert track.n_frames == 119 and np.isnan(track.acc[[3, 10, 11, 12, 50]]).all()
    assert np.isfinite(np.delete(track.acc, [3, 10, 11, 12, 50], axis=0)).all()


def test_a_file_without_configuration_is_refused_by_name(tmp_path):
    path = tmp_path / "noise.xbus"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(MotionFileError, match="noise.xbus: is not an Xbus log"):
        replay_log(path)


def test_replay_command_writes_one_export_per_sensor(tmp_path, capsys):
    device, wire = streamed(5, 60)
    log = tmp_path / "t.xbus"
    with RawLogWriter(log, encode_configuration(device.configuration())) as writer:
        writer.write(wire)
    mapping = tmp_path / "m.toml"
    mapping.write_text(device.mapping_toml())
    assert main(["replay", str(log), "--out", str(tmp_path / "out"), "--mapping", str(mapping)]) == 0
    assert "60 samples of 5 MTx at 100 Hz" in capsys.readouterr().out
    back = read_xsens_trial(tmp_path / "out")
    assert set(back.names) == set(device.mapping().values()) and back.n_frames == 60


def test_export_sensors_of_a_c3d_file_reads_back(shared_data, tmp_path):
    from app.io.loader import load_motion, sensors_of
    path = next((shared_data / "hdm05" / "c3d").glob("*.c3d"))
    assert main(["export-sensors", str(path), "--out", str(tmp_path)]) == 0
    back = read_xsens_trial(tmp_path)
    virtual = sensors_of(load_motion(path))
    assert set(back.names) == set(virtual.names) and back.rate == virtual.rate
    for name in virtual.names:
        np.testing.assert_allclose(back.sensor(name).acc, virtual.sensor(name).acc, rtol=1e-8, atol=1e-9)
