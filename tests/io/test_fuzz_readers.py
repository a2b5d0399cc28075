"""Seeded fuzzing of every reader, in-process: ~100 mutations of the real files per family.

Each mutated file must either be read or refused with a :class:`MotionFileError` of at most 300
characters that names a file of the case; any other exception, or any warning (pytest turns
warnings into errors), fails the test.  C3D files that pass :func:`inspect_c3d` are first read by
ezc3d in a forked child (:func:`probe_native_reader`), so a file that would crash ezc3d fails the
test instead of killing pytest.  The full corpus through the real command is
``benchmarks/fuzz_inputs.py``; its mutations are the same (``benchmarks/fuzz_corpus.py``).
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

from app.io.errors import MAX_MESSAGE, MotionFileError
from app.io.library.isolation import probe_native_reader
from app.io.loader import load_motion
from app.io.mtx.replay import replay_log

REPO = Path(__file__).resolve().parents[2]
CASES = 100
SEED = 2026


def _corpus():
    spec = importlib.util.spec_from_file_location("fuzz_corpus", REPO / "benchmarks" / "fuzz_corpus.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_corpus"] = module  # dataclasses look their module up while the class is made
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def corpus(shared_data):
    module = _corpus()
    return module, module.sources(shared_data)


def _read(case, folder: Path) -> None:
    """What the command of ``case`` reads, in-process."""
    args = [a.replace("{dir}", str(folder)) for a in case.argv]
    if args[0] == "replay":
        replay_log(args[1])
        return
    path = Path(args[1])
    skeleton = args[args.index("--skeleton") + 1] if "--skeleton" in args else None
    if path.suffix == ".c3d":
        probe_native_reader(path)
    load_motion(path, skeleton=skeleton)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the C3D probe forks")
@pytest.mark.parametrize("family", ["c3d_random", "c3d_param_byte", "amc_asf", "mtmanager", "dot_mvnx",
                                    "xbus_log"])
def test_every_mutation_is_read_or_refused_cleanly(corpus, family, tmp_path):
    module, sources = corpus
    outcomes = {"read": 0, "refused": 0}
    for number in range(CASES):
        case = module.FAMILIES[family](sources, SEED, number)
        folder = tmp_path / str(number)
        folder.mkdir()
        for name, data in case.files.items():
            (folder / name).write_bytes(data)
        try:
            _read(case, folder)
            outcomes["read"] += 1
        except MotionFileError as exc:
            text = f"xmodal: error: {exc}"
            assert len(text) <= MAX_MESSAGE, f"case {number} ({case.what}): {len(text)} characters"
            assert "\n" not in text, f"case {number} ({case.what}): more than one line"
            assert any(name in exc.path for name in case.files), f"case {number} ({case.what}) blames {exc.path}"
            outcomes["refused"] += 1
    assert sum(outcomes.values()) == CASES
    # the corpus must exercise both sides: mutations that survive and mutations that are caught
    assert outcomes["refused"] > 0, outcomes
