"""A real dask cluster for tests: a `dask scheduler` and `dask worker` processes on 127.0.0.1.

Shared by the resident-shard tests (tests/io/test_cluster_resident.py) and the window's cluster search
(tests/ui/test_retrieval_cluster.py); importable from every test folder (tests/ is on the path of its
conftest).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WAIT_S = 90  # the machine may be busy: processes start slowly, but never unbounded


def _dask_command() -> list[str]:
    script = Path(sys.executable).with_name("dask")
    if not script.is_file():
        pytest.skip("the dask command line is not installed next to this Python")
    return [str(script)]


@contextlib.contextmanager
def real_cluster(tmp: Path, workers: int = 2, env: dict | None = None):
    """A scheduler and ``workers`` worker processes (no nanny: a killed worker stays dead); yields
    ``(address, {"scheduler": Popen, "workers": [Popen]})``; every process is killed on exit."""
    environment = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    environment.pop("DASK_SCHEDULER_ADDRESS", None)
    tmp.mkdir(parents=True, exist_ok=True)
    file = tmp / "scheduler.json"
    processes = {"workers": []}
    logs = []
    try:
        log = open(tmp / "scheduler.log", "w")
        logs.append(log)
        processes["scheduler"] = subprocess.Popen(
            _dask_command() + ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(file)], env=environment, stdout=log, stderr=log)
        deadline = time.monotonic() + WAIT_S
        while not file.is_file() or not file.read_text().strip():
            if processes["scheduler"].poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"the dask scheduler did not start: {(tmp / 'scheduler.log').read_text()[-500:]}")
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        for i in range(workers):
            log = open(tmp / f"worker{i}.log", "w")
            logs.append(log)
            processes["workers"].append(subprocess.Popen(
                _dask_command() + ["worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                   "--host", "127.0.0.1", "--name", f"w{i}"], env=environment, stdout=log,
                stderr=log))
        yield address, processes
    finally:
        for process in processes["workers"] + [processes.get("scheduler")]:
            if process is not None and process.poll() is None:
                process.kill()
            if process is not None:
                process.wait(timeout=WAIT_S)
        for log in logs:
            log.close()


@contextlib.contextmanager
def connected(address: str, workers: int):
    from distributed import Client

    with Client(address, timeout=WAIT_S) as client:
        client.wait_for_workers(workers, timeout=WAIT_S)
        yield client
