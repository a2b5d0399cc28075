"""Round two of the hardening issue, defect 1: no write outside the output folder, whatever names a file holds.

The writes are traced with an audit hook (``open`` for writing, ``os.rename``/``os.replace``,
``os.mkdir``, ``os.remove``) in a child process running ``app.main.main`` as the ``xmodal`` command.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.io.xsens.names import body_place

REPO = Path(__file__).resolve().parents[2]
EVIL = "p/../../../../../../../../../elsewhere/ESCAPED"

TRACER = r"""
import json, os, sys
log = open(sys.argv[1], "w")
WRITE = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC
def hook(event, args):
    paths = []
    if event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        mode, flags = args[1], args[2]
        if (mode and any(c in mode for c in "wax+")) or (mode is None and flags & WRITE):
            paths.append(args[0])
    elif event in ("os.rename", "os.mkdir", "os.remove", "os.symlink", "os.link", "os.truncate"):
        paths.extend(a for a in args[:2] if isinstance(a, (str, bytes, os.PathLike)))
    for p in paths:
        p = os.fsdecode(p)
        if p != sys.argv[1]:
            log.write(json.dumps([event, os.path.abspath(p)]) + "\n"); log.flush()
sys.addaudithook(hook)
from app.main import main
sys.exit(main(sys.argv[2:]))
"""


def traced(tmp_path: Path, *args) -> tuple[subprocess.CompletedProcess, list[Path]]:
    """Run ``xmodal ARGS`` with every write traced; (the finished process, the paths written)."""
    log = tmp_path / "writes.jsonl"
    # matplotlib's font and config cache (evaluate's figures) goes where it is told, like the others
    env = dict(os.environ, PYTHONPATH=str(REPO), MPLCONFIGDIR=str(tmp_path / "mplconfig"))
    done = subprocess.run([sys.executable, "-c", TRACER, str(log), *map(str, args)], cwd=REPO, text=True,
                          capture_output=True, timeout=300, env=env)
    writes = [Path(json.loads(line)[1]) for line in log.read_text().splitlines()]
    caches = [Path(env[v]).resolve() for v in ("XMODAL_CACHE", "NUMBA_CACHE_DIR", "MPLCONFIGDIR") if v in env]
    ignored = ("/dev/", "__pycache__")  # the compiled-kernel cache and Python's byte code are not outputs
    return done, [w for w in writes if not any(w.resolve().is_relative_to(c) for c in caches)
                  and not any(i in str(w) for i in ignored)]


def mvnx(path: Path, labels: list[str]) -> Path:
    """A two-frame MVNX file with one sensor per label (labels given as XML attribute text)."""
    n = len(labels)
    frames = "".join(
        f"<frame index='{i}' type='normal'><sensorOrientation>{' '.join(['1 0 0 0'] * n)}</sensorOrientation>"
        f"<sensorAcceleration>{' '.join(['0 0 9.81'] * n)}</sensorAcceleration></frame>" for i in range(3))
    sensors = "".join(f'<sensor label="{label}"/>' for label in labels)
    path.write_text(f"<mvnx><subject frameRate='60'><sensors>{sensors}</sensors><frames>{frames}</frames>"
                    "</subject></mvnx>", encoding="utf-8")
    return path


def test_export_sensors_writes_nothing_outside_out_whatever_the_labels(tmp_path):
    source = mvnx(tmp_path / "s.mvnx", [EVIL, "Left&#10;Hand", "..", "/etc/passwd"])
    out = tmp_path / "deep" / "a" / "b" / "c" / "d" / "e" / "f" / "g" / "h" / "out"
    (tmp_path / "elsewhere").mkdir()
    # the folder the unsanitised name went through, so the old code reached ../elsewhere/ESCAPED.txt
    (out / f"s-{body_place(EVIL)}_p").mkdir(parents=True)
    done, writes = traced(tmp_path, "export-sensors", source, "--out", out)
    assert done.returncode in (0, 2), done.stderr
    outside = [w for w in writes if not w.resolve().is_relative_to(out.resolve())]
    assert not outside, outside
    assert not list((tmp_path / "elsewhere").iterdir())
    if done.returncode == 0:  # every export written reads back (no header line broken by a newline)
        from app.io.xsens.mtmanager import read_mtmanager
        for line in done.stdout.splitlines():
            read_mtmanager(line.removeprefix("export: "))


@pytest.mark.parametrize("stem", ["../x", "/tmp/abs", "a/b", "x\ny", ".."])
def test_a_stem_that_is_a_path_is_refused_with_one_line(tmp_path, stem):
    source = mvnx(tmp_path / "s.mvnx", ["Pelvis"])
    out = tmp_path / "out"
    done, writes = traced(tmp_path, "export-sensors", source, "--out", out, "--stem", stem)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "--stem" in lines[0], done.stderr
    assert not writes


def test_a_long_out_name_works(tmp_path):
    source = mvnx(tmp_path / "s.mvnx", ["Pelvis", "LeftForeArm", "RightForeArm", "LeftLowerLeg", "RightLowerLeg"])
    out = tmp_path / ("o" * 241 + ".csv")  # 245 characters: the temporary name must stay within 255
    done, writes = traced(tmp_path, "features", source, "--set", "ghat", "--out", out)
    assert done.returncode == 0, done.stderr
    assert out.is_file() and [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def _hostile_mapping(path: Path) -> Path:
    """Device ids of the simulator's first two units named with a traversal and an absolute path (a
    newline is refused before anything is written: test_hardening_values)."""
    path.write_text('[[sensors]]\ndevice_id = "00300A10"\nname = "../../../../elsewhere/ESCAPED"\n'
                    '[[sensors]]\ndevice_id = "00300A11"\nname = "/etc/passwd"\n', encoding="utf-8")
    return path


def _writing_commands(tmp_path: Path, out: Path) -> dict[str, list]:
    """Every writing command, each fed names that would be paths (labels, mapping names), into ``out``."""
    five = ["Pelvis", "LeftForeArm", "RightForeArm", "LeftLowerLeg", "RightLowerLeg"]
    source = mvnx(tmp_path / "s.mvnx", [EVIL, "..", "/etc/passwd", *five])
    docs = tmp_path / "docs"
    docs.mkdir(exist_ok=True)
    mvnx(docs / "evil.mvnx", [EVIL, *five])
    mapping = _hostile_mapping(tmp_path / "m.toml")
    sys.path.insert(0, str(REPO / "benchmarks"))
    from fuzz_corpus import recorder_log
    (tmp_path / "take.xbus").write_bytes(recorder_log(2, 100))
    return {
        "export-sensors": ["export-sensors", source, "--out", out / "exp"],
        "export-sensors --mapping": ["export-sensors", source, "--out", out / "exp", "--mapping", mapping],
        "features": ["features", source, docs / "evil.mvnx", "--set", "ghat", "--out", out / "f.csv"],
        "index": ["index", docs, "--out", out / "lib", "--quiet"],
        "demo": ["demo", "--out", out / "demo"],
        "record": ["record", "--port", "xmodalsim://demo?sensors=2", "--out", out / "take", "--duration", "1",
                   "--mapping", mapping],
        "replay": ["replay", tmp_path / "take.xbus", "--out", out / "replay", "--mapping", mapping],
        "evaluate": ["evaluate", "--queries", source, "--library", out / "lib", "--sets", "ghat",
                     "--out", out / "ev"],
    }


@pytest.mark.parametrize("command", ["export-sensors", "export-sensors --mapping", "features", "index", "demo",
                                     "record", "replay", "evaluate"])
def test_no_command_writes_outside_its_output_folder_whatever_names_a_file_holds(tmp_path, command):
    out = tmp_path / "deep" / "a" / "b" / "c" / "d" / "e" / "f" / "g" / "h" / "out"
    out.mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    commands = _writing_commands(tmp_path, out)
    if command == "evaluate":  # a library to evaluate against, made first (its writes are index's)
        traced(tmp_path, *commands["index"])
    done, writes = traced(tmp_path, *commands[command])
    outside = [w for w in writes if not w.resolve().is_relative_to(out.resolve())]
    assert not outside, outside
    assert not list((tmp_path / "elsewhere").iterdir())
    assert done.returncode == 0 and writes, (done.returncode, done.stderr[-300:])  # names that are paths: written
