"""The DTW exactness tests again, in one subprocess per compile target.

numba compiles for ``NUMBA_CPU_NAME``/``NUMBA_CPU_FEATURES``; the kernels pick
their multiply-add rule and SIMD width from that target
(:mod:`app.core.dtw.codegen.target`), so each target is a different build of every
kernel.  ``generic`` has no FMA (the case that used to break ``==``);
``haswell`` with its own features is AVX2 + FMA (``NUMBA_CPU_NAME=haswell``
alone would keep this host's AVX-512); ``host`` is the machine itself.  The
subprocess also checks that the build really is for that target
(``XMODAL_EXPECT_DTW_TARGET``).  Slow the first time after a kernel change
(every kernel the exactness tests use compiles for the target), cached after.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

TARGETS = {
    "generic": {"NUMBA_CPU_NAME": "generic", "XMODAL_EXPECT_DTW_TARGET": "plain,16"},
    "avx2": {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": "", "XMODAL_EXPECT_DTW_TARGET": "fma,32"},
    "host": {"NUMBA_CPU_NAME": "host"},
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(TARGETS))
def test_exactness_holds_on_target(name):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CPU", "XMODAL_EXPECT"))}
    env.update(TARGETS[name])
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                             "-o", "faulthandler_timeout=0", "tests/core/test_dtw_exactness.py"],
                            cwd=REPO, env=env, capture_output=True, text=True, timeout=3600)
    assert result.returncode == 0, f"{name}:\n{result.stdout[-3000:]}\n{result.stderr[-2000:]}"
