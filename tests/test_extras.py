"""Optional extras: without ``xmodal[cluster]`` the dask options say how to get it, in one line, exit 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import app

REPO = Path(app.__file__).resolve().parent.parent

WITHOUT_DASK = """
import sys
class NoDask:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('dask', 'distributed'):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, NoDask())
from app.main import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("option", [["--distributed"], ["--scheduler", "tcp://127.0.0.1:8786"]])
def test_dask_options_without_the_cluster_extra_name_it(tmp_path, option):
    args = ["evaluate", *option, "--benchmark", "hdm05", "--data", str(tmp_path / "absent"),
            "--out", str(tmp_path / "out")]
    out = subprocess.run([sys.executable, "-c", WITHOUT_DASK, *args], capture_output=True, text=True,
                         cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(REPO)), timeout=300)
    assert out.returncode == 2, out.stderr
    assert out.stderr.count("\n") == 1 and "xmodal[cluster]" in out.stderr and out.stdout == ""
    assert not (tmp_path / "out").exists()  # refused before anything was read or written


def test_with_dask_installed_nothing_is_said():
    from app.io.cluster.ranking import dask_missing
    assert dask_missing() is None  # the test extra includes the cluster extra
