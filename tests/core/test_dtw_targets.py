"""The DTW exactness tests again, in subprocesses compiled for other CPUs.

numba compiles for ``NUMBA_CPU_NAME``/``NUMBA_CPU_FEATURES``; the kernels pick
their multiply-add rule and SIMD width from that target
(:mod:`app.core.dtw.target`), so each target is a different build of every
kernel.  ``generic`` has no FMA (the case that used to break ``==``);
``haswell`` with its own features is AVX2 + FMA (``NUMBA_CPU_NAME=haswell``
alone would keep this host's AVX-512); ``host`` is the machine itself.
Slow the first time (every kernel compiles for the target), cached after.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

TARGETS = {
    "generic": ({"NUMBA_CPU_NAME": "generic"}, False, 16),
    "avx2": ({"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": ""}, True, 32),
    "host": ({"NUMBA_CPU_NAME": "host"}, None, None),
}


def run(env_extra, *args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CPU")}
    env.update(env_extra)
    return subprocess.run([sys.executable, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=3600)


@pytest.mark.parametrize("name", list(TARGETS))
def test_exactness_holds_on_target(name):
    env, fused, width = TARGETS[name]
    probe = run(env, "-c", "import json; from app.core.dtw import target; print(json.dumps(target.describe()))")
    assert probe.returncode == 0, probe.stderr
    described = json.loads(probe.stdout)
    if fused is not None:  # numba honours the variables: the kernels really are built for that CPU
        assert (described["fused_multiply_add"], described["vector_bytes"]) == (fused, width), described
    result = run(env, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "tests/core/test_dtw_exactness.py")
    assert result.returncode == 0, f"{described}\n{result.stdout[-3000:]}\n{result.stderr[-2000:]}"
