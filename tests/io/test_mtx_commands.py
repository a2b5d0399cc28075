"""``xmodal simulate-mtx`` and ``xmodal record`` as separate processes, stopped with SIGINT."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.io.xsens.trial import read_xsens_trial

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the simulator serves a POSIX pseudo-terminal")
REPO = Path(__file__).resolve().parents[2]
PLACES = {"hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", "right_lower_leg"}


def _line_starting(proc, prefix: str, deadline: float) -> str:
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            raise AssertionError(f"simulate-mtx ended early: {proc.stderr.read()}")
        if line.startswith(prefix):
            return line[len(prefix):].strip()
    raise AssertionError(f"no '{prefix}' line")


def test_simulator_and_recorder_commands_stop_cleanly_on_sigint(tmp_path):
    mapping = tmp_path / "sim.toml"
    sim = subprocess.Popen([sys.executable, "-m", "app", "simulate-mtx", "--sensors", "5", "--rate", "100",
                            "--mapping-out", str(mapping)], cwd=REPO, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rec = None
    try:
        port = _line_starting(sim, "port:", time.monotonic() + 60)
        out = tmp_path / "take"
        rec = subprocess.Popen([sys.executable, "-m", "app", "record", "--port", port, "--out", str(out),
                                "--mapping", str(mapping)], cwd=REPO, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        log = out / "take.xbus"
        deadline = time.monotonic() + 30
        while (not log.exists() or log.stat().st_size < 30 * 269) and time.monotonic() < deadline:
            assert rec.poll() is None, rec.stderr.read()
            time.sleep(0.05)
        rec.send_signal(signal.SIGINT)
        stdout, stderr = rec.communicate(timeout=30)
        assert rec.returncode == 0, stderr
        assert "0 dropped" in stdout and "export:" in stdout
        back = read_xsens_trial(out)
        assert set(back.names) == PLACES and back.n_frames >= 30
        sim.send_signal(signal.SIGINT)
        sim.communicate(timeout=30)
        assert sim.returncode == 0
    finally:
        for proc in (rec, sim):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.communicate()
