"""The in-process simulator behind the pyserial URL ``xmodalsim://``: the same host code as a real port."""

from __future__ import annotations

import time

import pytest
import serial

from app.io.mtx.errors import MtxPortError
from app.io.mtx.faults import FaultPlan
from app.io.mtx.protocol_xmodalsim import Serial, serve
from app.io.mtx.recorder import Recorder
from app.io.mtx.session import MtxSession
from app.io.mtx.signals import synthetic_signals
from app.io.mtx.simulator import VirtualDevice
from app.io.xsens.trial import read_xsens_trial


def make_device(n_sensors=5, **options):
    return VirtualDevice(synthetic_signals(n_sensors, 400), **options)


def test_serial_for_url_returns_the_projects_port_class():
    with serve(make_device(1), power_on=False) as sim:
        port = serial.serial_for_url(sim.port, timeout=0.1)
        try:
            assert isinstance(port, Serial) and port.is_open and port.in_waiting == 0
        finally:
            port.close()


def test_a_session_reads_the_device_and_records_a_take_that_reads_back(tmp_path):
    with serve(make_device(5), power_on=False) as sim:
        with MtxSession(sim.port) as session:
            info = session.read_device_info()
        assert info.xbus_master and len(info.device_ids) == 5 and info.port == sim.port
        recorder = Recorder(sim.port, tmp_path / "take", rate=100.0, mapping=sim.device.mapping())
        recorder.start()
        while recorder.poll().samples < 50 and not recorder.ended:
            time.sleep(0.02)
        result = recorder.stop()
    assert result.status.samples >= 50 and result.status.dropped == 0 and len(result.exports) == 5
    back = read_xsens_trial(tmp_path / "take", sim.device.mapping())
    assert back.n_frames == result.status.samples and "hip" in back.names


def test_the_baud_rate_search_finds_a_device_at_another_rate():
    """At the wrong host rate the device's bytes are noise, as on a UART; the search must move on."""
    with serve(make_device(1, baudrate=460800), power_on=False) as sim:
        with MtxSession(sim.port, probe_baudrates=(115200, 460800)) as session:
            assert session.read_device_info().baudrate == 460800


def test_a_vanished_device_is_a_port_error_naming_the_url(tmp_path):
    with serve(make_device(1), FaultPlan(disconnect_after=30), power_on=False) as sim:
        recorder = Recorder(sim.port, tmp_path / "take", rate=100.0)
        recorder.start()
        deadline = time.monotonic() + 10
        while not recorder.ended and time.monotonic() < deadline:
            recorder.poll()
            time.sleep(0.02)
        result = recorder.stop()
    assert result.status.ended and sim.port in result.status.ended and "went away" in result.status.ended
    assert 0 < result.status.samples <= 30


def test_an_unregistered_name_starts_a_demo_device_for_as_long_as_the_port_is_open():
    with MtxSession("xmodalsim://demo?sensors=1&rate=50") as session:
        info = session.read_device_info()
    assert not info.xbus_master and len(info.device_ids) == 1


@pytest.mark.parametrize("url, words", [("xmodalsim://demo?colour=red", "unknown option 'colour'"),
                                        ("xmodalsim://demo?sensors=five", "sensors must be a number")])
def test_bad_urls_are_refused_with_the_reason(url, words):
    with pytest.raises(MtxPortError) as caught:
        MtxSession(url)
    assert url in str(caught.value) and words in str(caught.value)
