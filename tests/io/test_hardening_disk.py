"""Round two of the hardening issue, defect 2: a nearly full disk and a read-only folder give exit 2 with
one line for every writing command, never a signal or exit 3, and leave what existed intact.

The real faults need a small tmpfs (root and ``mount``); those tests skip without one.  The
pre-allocation of the memory-mapped store is also tested with ``posix_fallocate`` made to fail.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from app.main import main

REPO = Path(__file__).resolve().parents[2]


def xmodal(cwd: Path, *args, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout, env=dict(os.environ, PYTHONPATH=str(REPO)))


def one_line_refusal(done: subprocess.CompletedProcess, name: str) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (done.returncode, done.stderr[-400:])
    assert len(lines) == 1 and len(lines[0]) <= 300 and name in lines[0], lines
    return lines[0]


def _tmpfs(folder: Path, options: str):
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True)
    if done.returncode:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.decode().strip()[:80]})")
    return folder


@pytest.fixture
def small_disk(tmp_path):
    folder = _tmpfs(tmp_path / "disk", "size=3m")
    yield folder
    subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def read_only(tmp_path):
    folder = _tmpfs(tmp_path / "ro", "ro,size=1m")
    yield folder
    subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def motions(shared_data, tmp_path) -> Path:
    """About 60 HDM05 takes and their skeletons (a library of ~700 KB)."""
    folder = tmp_path / "motions"
    folder.mkdir()
    for cls in ("depositFloorR", "grabHighR"):
        for amc in sorted((shared_data / "hdm05/cut_amc" / cls).glob("*.amc")):
            shutil.copy(amc, folder)
    for asf in (shared_data / "hdm05/asf").glob("*.asf"):
        shutil.copy(asf, folder)
    return folder


def _fill(disk: Path, leave_kb: int) -> None:
    stats = os.statvfs(disk)
    free = stats.f_bavail * stats.f_frsize
    with open(disk / "fill", "wb") as handle:
        handle.write(b"\0" * max(free - leave_kb * 1024, 0))


@pytest.mark.parametrize("leave_kb", [100, 400, 700])
def test_index_on_a_nearly_full_disk_is_one_line_not_sigbus(small_disk, motions, leave_kb):
    _fill(small_disk, leave_kb)
    done = xmodal(small_disk, "index", motions, "--out", small_disk / "lib", "--quiet")
    assert done.returncode >= 0, f"killed by signal {-done.returncode}"
    line = one_line_refusal(done, str(small_disk / "lib"))
    assert "full" in line
    assert not [p for p in (small_disk / "lib").rglob("*") if ".partial" in p.name]


def test_a_failed_index_leaves_the_library_that_existed(small_disk, motions, tmp_path):
    few = tmp_path / "few"
    few.mkdir()
    for path in sorted(motions.glob("*.amc"))[:4] + list(motions.glob("*.asf")):
        shutil.copy(path, few)
    assert xmodal(small_disk, "index", few, "--out", small_disk / "lib", "--quiet").returncode == 0
    before = {p: p.read_bytes() for p in (small_disk / "lib").rglob("*") if p.is_file() and p.name != ".writer.lock"}
    _fill(small_disk, 64)
    one_line_refusal(xmodal(small_disk, "index", motions, "--out", small_disk / "lib", "--quiet"), "lib")
    after = {p: p.read_bytes() for p in (small_disk / "lib").rglob("*") if p.is_file() and p.name != ".writer.lock"}
    assert after == before


def test_every_writing_command_into_a_read_only_folder_is_one_line(shared_data, read_only, motions, tmp_path):
    amc = shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc"
    library = tmp_path / "lib"
    few = tmp_path / "few"
    few.mkdir()
    for path in sorted(motions.glob("*.amc"))[:3] + list(motions.glob("*.asf")):
        shutil.copy(path, few)
    assert xmodal(tmp_path, "index", few, "--out", library, "--quiet").returncode == 0
    for args in (["features", amc, "--set", "ghat", "--out", read_only / "f.csv"],
                 ["features", amc, "--set", "ghat", "--out", read_only / "f.npz"],
                 ["demo", "--out", read_only / "demo"],
                 ["export-sensors", amc, "--out", read_only / "exp"],
                 ["index", few, "--out", read_only / "lib"],
                 ["evaluate", "--queries", amc, "--library", library, "--sets", "ghat", "--out", read_only / "ev"],
                 ["record", "--port", "xmodalsim://demo?sensors=1", "--out", read_only / "take", "--duration", "1"]):
        one_line_refusal(xmodal(tmp_path, *args), str(read_only))


def test_the_store_reserves_its_space_before_mapping(shared_data, tmp_path, monkeypatch, capsys):
    folder = tmp_path / "in"
    folder.mkdir()
    shutil.copy(shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc", folder)
    shutil.copy(shared_data / "hdm05/asf/HDM_dg.asf", folder)
    reserved = []

    def full(fd, offset, length):
        reserved.append(length)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "posix_fallocate", full)
    assert main(["index", str(folder), "--out", str(tmp_path / "lib"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert reserved and len(err) == 1 and "full" in err[0] and "lib" in err[0], err
    assert not list((tmp_path / "lib" / "features").glob("*.npy"))


def test_every_writing_command_on_a_full_disk_is_one_line_and_keeps_what_existed(shared_data, small_disk,
                                                                                   motions, tmp_path):
    """The read-only test's commands on a disk with no space left: exit 2 with one line naming the output
    (never a signal, exit 3 or a traceback), and a library that was on the disk left byte for byte."""
    sys.path.insert(0, str(REPO / "benchmarks"))
    from fuzz_corpus import recorder_log
    amc = shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc"
    few = tmp_path / "few"
    few.mkdir()
    for path in sorted(motions.glob("*.amc"))[:3] + list(motions.glob("*.asf")):
        shutil.copy(path, few)
    library = small_disk / "lib"
    assert xmodal(tmp_path, "index", few, "--out", tmp_path / "lib", "--quiet").returncode == 0
    # copied: new inodes and change times, so index's check of the stores finds new fingerprints (it used
    # to record them at once, changing the catalog of a run that then failed)
    shutil.copytree(tmp_path / "lib", library)
    log = tmp_path / "take.xbus"
    log.write_bytes(recorder_log(2, 100))
    before = {p: p.read_bytes() for p in library.rglob("*") if p.is_file() and p.name != ".writer.lock"}
    _fill(small_disk, 0)
    for args in (["features", amc, "--set", "ghat", "--out", small_disk / "f.csv"],
                 ["features", amc, "--set", "ghat", "--out", small_disk / "f.npz"],
                 ["demo", "--out", small_disk / "demo"],
                 ["export-sensors", amc, "--out", small_disk / "exp"],
                 ["index", motions, "--out", library, "--quiet"],
                 ["evaluate", "--queries", amc, "--library", library, "--sets", "ghat", "--out", small_disk / "ev"],
                 ["record", "--port", "xmodalsim://demo?sensors=1", "--out", small_disk / "take", "--duration", "1"],
                 ["replay", log, "--out", small_disk / "replay"]):
        done = xmodal(tmp_path, *args)
        assert done.returncode >= 0, (args[0], f"killed by signal {-done.returncode}")
        lines = done.stderr.strip().splitlines()
        last = lines[-1] if lines else ""
        assert done.returncode == 2 and str(small_disk) in last and len(last) <= 300, (args[0], done.stderr[-300:])
        assert args[0] in ("index", "evaluate") or len(lines) == 1, (args[0], lines)  # these two print progress
    after = {p: p.read_bytes() for p in library.rglob("*") if p.is_file() and p.name != ".writer.lock"}
    assert after == before


@pytest.mark.parametrize("unchanged", [True, False])
@pytest.mark.parametrize("leave_kb", [4, 16, 48])
def test_a_full_disk_under_a_sound_library_is_never_taken_for_damage(small_disk, motions, tmp_path, leave_kb,
                                                                     unchanged):
    """With a few KB left, SQLite cannot create its journal ("database or disk is full"): index used to
    call that damage, set the sound library aside (``*.damaged``) and fail to rebuild it."""
    few = tmp_path / "few"
    few.mkdir()
    for path in sorted(motions.glob("*.amc"))[:3] + list(motions.glob("*.asf")):
        shutil.copy(path, few)
    assert xmodal(tmp_path, "index", few, "--out", tmp_path / "lib", "--quiet").returncode == 0
    library = small_disk / "lib"
    shutil.copytree(tmp_path / "lib", library)
    before = {p: p.read_bytes() for p in library.rglob("*") if p.is_file() and p.name != ".writer.lock"}
    _fill(small_disk, leave_kb)
    done = xmodal(tmp_path, "index", few if unchanged else motions, "--out", library, "--quiet")
    assert done.returncode in (0, 2), done.stderr[-300:]
    if done.returncode == 2:
        one_line_refusal(done, str(library))
        after = {p: p.read_bytes() for p in library.rglob("*") if p.is_file() and p.name != ".writer.lock"}
        assert after == before
    assert not list(library.rglob("*.damaged"))
