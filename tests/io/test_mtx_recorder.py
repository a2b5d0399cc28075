"""Recording through the pty: exports that read back equal, a log that survives SIGKILL and a vanished port."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from app.io.mtx.errors import MtxPortError
from app.io.mtx.faults import FaultPlan
from app.io.mtx.pty_server import PtySimulator
from app.io.mtx.recorder import Recorder
from app.io.mtx.replay import replay_log
from app.io.mtx.session import MtxSession
from app.io.mtx.signals import synthetic_signals
from app.io.mtx.simulator import VirtualDevice
from app.io.xsens.trial import load_device_mapping, read_xsens_trial

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the simulator serves a POSIX pseudo-terminal")
REPO = Path(__file__).resolve().parents[2]


def make_simulator(n_sensors=5, faults=FaultPlan(), counter_start=0):
    signals = synthetic_signals(n_sensors, 400)
    return PtySimulator(VirtualDevice(signals, counter_start=counter_start), faults, power_on=False), signals


def record(sim, out, samples, mapping=None):
    recorder = Recorder(sim.port, out, rate=100.0, mapping=mapping)
    recorder.start()
    while recorder.poll().samples < samples and not recorder.ended:
        time.sleep(0.02)
    return recorder.stop()


def test_exports_read_back_into_the_same_numbers_and_match_the_replayed_log(tmp_path):
    sim, signals = make_simulator(counter_start=65500)  # the counter wraps during the take
    with sim:
        mapping_file = tmp_path / "sim.toml"
        mapping_file.write_text(sim.device.mapping_toml())
        mapping = load_device_mapping(mapping_file)
        result = record(sim, tmp_path / "take", 80, mapping)
    assert result.status.samples >= 80 and result.status.dropped == 0 and len(result.exports) == 5
    back = read_xsens_trial(tmp_path / "take", mapping)
    assert set(back.names) == {"hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", "right_lower_leg"}
    assert back.rate == 100.0 and back.n_frames == result.status.samples
    replayed = replay_log(result.log, mapping).recording
    for k, name in enumerate(sim.device.mapping().values()):
        track, again = back.sensor(name), replayed.sensor(name)
        for field in ("acc", "gyr", "mag", "quat"):
            # the wire carries float32, the export 9 significant digits: exact round trip
            np.testing.assert_array_equal(getattr(track, field).astype(np.float32),
                                          getattr(again, field).astype(np.float32))
            np.testing.assert_array_equal(getattr(track, field).astype(np.float32),
                                          getattr(signals, field)[:track.n_frames, k].astype(np.float32))
        np.testing.assert_array_equal(track.counter % 65536, (65500 + np.arange(track.n_frames)) % 65536)


def test_a_recording_joining_a_running_preview_holds_exactly_the_frames_of_its_log(tmp_path):
    sim, signals = make_simulator()
    with sim, MtxSession(sim.port) as session:
        session.read_device_info()
        session.configure(100.0)
        buffer = session.start(collect=False)  # a live preview: shown, not recorded
        assert buffer.wait_for(30, timeout=10.0)
        assert buffer.drain().n_samples == 0 and not (tmp_path / "take").exists()
        before = int(buffer.snapshot(last=1).counter[-1])
        recorder = Recorder.on_stream(session, tmp_path / "take", mapping=sim.device.mapping(), keep_samples=True)
        recorder.start()
        while recorder.poll().samples < 40 and not recorder.ended:
            time.sleep(0.02)
        result = recorder.stop()
        seen = buffer.stats.samples
        assert session.measuring and buffer.wait_for(seen + 10, timeout=10.0)  # the preview goes on
        with pytest.raises(MtxPortError, match="measuring"):
            session.configure(50.0)  # settings change in Config state only
    block = recorder.samples()
    assert block.counter[0] > before and result.status.samples == block.n_samples >= 40
    np.testing.assert_array_equal(np.diff(block.counter), 1)
    assert result.status.dropped == 0 and result.status.checksum_errors == 0 and len(result.exports) == 5
    replayed = replay_log(result.log, sim.device.mapping())
    report = replayed.report  # the log starts and ends on a frame boundary: nothing skipped or cut
    assert report.samples == block.n_samples and report.bytes_skipped == 0 and report.unfinished_bytes == 0
    for k, name in enumerate(sim.device.mapping().values()):
        track = replayed.recording.sensor(name)
        np.testing.assert_array_equal(track.counter, block.counter)
        np.testing.assert_array_equal(track.acc, block.acc[:, k])
        np.testing.assert_array_equal(track.acc.astype(np.float32),
                                      signals.acc[block.counter % signals.n_frames, k].astype(np.float32))


def test_exports_stream_to_disk_while_recording_with_lost_samples_as_nan_rows(tmp_path):
    sim, _ = make_simulator(faults=FaultPlan(lose_samples=frozenset({12, 13, 40})))
    with sim:
        recorder = Recorder(sim.port, tmp_path / "take", rate=100.0)
        recorder.start()
        while recorder.poll().samples < 60 and not recorder.ended:
            time.sleep(0.02)
        recorder.wait_exported()  # the writer thread appends what poll drained
        during = [len(path.read_text().splitlines()) for path in recorder.exports.paths]
        result = recorder.stop()
    assert min(during) > 6 + 40  # header + column line + rows: on disk before stop
    with pytest.raises(RuntimeError, match="keep_samples"):
        recorder.samples()  # nothing of the take is held in memory
    streamed = read_xsens_trial(tmp_path / "take")
    replayed = replay_log(result.log).recording
    assert result.status.dropped == 3 and streamed.n_frames == replayed.n_frames == result.status.samples + 3
    for track in replayed.sensors:
        again = streamed.sensor(track.name)
        assert np.isnan(again.acc[[12, 13, 40]]).all() and np.isfinite(again.acc[:12]).all()
        np.testing.assert_array_equal(again.acc.astype(np.float32), track.acc.astype(np.float32))
        np.testing.assert_array_equal(again.quat.astype(np.float32), track.quat.astype(np.float32))


def test_a_failing_export_keeps_the_raw_log_and_says_how_to_rebuild(tmp_path, monkeypatch):
    from app.io.errors import MotionFileError
    from app.io.xsens.writer import MtManagerStream

    def full_disk(self, k, counter, values):
        raise MotionFileError(self.paths[k], "cannot be written (No space left on device)")

    sim, _ = make_simulator()
    with sim:
        recorder = Recorder(sim.port, tmp_path / "take", rate=100.0)
        recorder.start()
        monkeypatch.setattr(MtManagerStream, "write", full_disk)
        while recorder.poll().samples < 40 and not recorder.ended:
            time.sleep(0.02)
        result = recorder.stop()
    assert result.exports == () and "No space left" in result.export_error
    assert not list((tmp_path / "take").glob("*.txt"))  # no half export left to mislead
    assert replay_log(result.log).report.samples == result.status.samples >= 40
    assert any("xmodal replay" in line for line in result.lines())


def test_port_vanishing_while_recording_keeps_every_sample(tmp_path):
    sim, _ = make_simulator(faults=FaultPlan(disconnect_after=50))
    with sim:
        result = record(sim, tmp_path / "cut", 10_000)
    assert result.status.ended and "went away" in result.status.ended
    assert result.status.samples == sim.samples_written == 50
    assert read_xsens_trial(tmp_path / "cut").n_frames == 50
    assert replay_log(result.log).report.samples == 50


def test_recorder_killed_with_sigkill_leaves_a_replayable_log(tmp_path):
    sim, signals = make_simulator(n_sensors=1)
    out = tmp_path / "killed"
    log = out / "killed.xbus"
    with sim:
        proc = subprocess.Popen([sys.executable, "-m", "app", "record", "--port", sim.port, "--out", str(out)],
                                cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 30
            while (not log.exists() or log.stat().st_size < 118 + 40 * 59) and time.monotonic() < deadline:
                assert proc.poll() is None, proc.stderr.read().decode()
                time.sleep(0.05)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(10)
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.stderr.close()
        written = sim.samples_written
    size = log.stat().st_size
    result = replay_log(log)
    report = result.report
    assert report.samples >= 40 and report.dropped == 0 and report.checksum_errors == 0
    assert report.samples <= written
    # every complete frame in the file is a sample: bytes = Configuration + acks + samples + unfinished tail
    assert size - report.unfinished_bytes - report.samples * 59 in (5 + 118 + 5, 5 + 118)
    track = result.recording.sensors[0]
    np.testing.assert_array_equal(track.acc.astype(np.float32),
                                  signals.acc[:report.samples, 0].astype(np.float32))


def test_poll_drains_and_the_writer_thread_appends_the_exports(tmp_path, monkeypatch):
    """The caller of poll (the GUI thread in the live preview) never writes an export row."""
    import threading

    from app.io.xsens.writer import MtManagerStream
    writers = set()
    write = MtManagerStream.write

    def recording_write(self, k, counter, values):
        writers.add(threading.current_thread().name)
        return write(self, k, counter, values)

    monkeypatch.setattr(MtManagerStream, "write", recording_write)
    sim, _ = make_simulator()
    with sim:
        recorder = Recorder(sim.port, tmp_path / "take", rate=100.0)
        recorder.start()
        while recorder.poll().samples < 40 and not recorder.ended:
            time.sleep(0.02)
        result = recorder.stop()
    assert writers == {"xmodal-export-take"}
    assert threading.current_thread().name not in writers
    assert len(result.exports) == 5 and read_xsens_trial(tmp_path / "take").n_frames >= 40


def test_the_status_line_gives_no_rate_in_the_first_second():
    """Issue 24, point 7: "0.0 Hz" in the first second read as a device sending nothing."""
    from app.io.mtx.recorder import RecorderStatus
    early = RecorderStatus(0.4, 12, 0.0, 0, 0, None).line()
    assert "0.0 Hz" not in early and "… Hz" in early
    assert "100.0 Hz" in RecorderStatus(2.0, 200, 100.0, 0, 0, None).line()


def test_record_help_names_the_simulator():
    import argparse

    from app.commands import record
    parser = argparse.ArgumentParser()
    record.add_arguments(parser)
    assert "xmodalsim://" in parser.format_help()
