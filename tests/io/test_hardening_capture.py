"""Round two of the hardening issue, defects 3 and 4: two recorders into one name keep everything they
report; a lock file that is a link or a FIFO is refused with one line (its target untouched)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.io.errors import MotionFileError
from app.io.library.lock import library_writer
from app.io.mtx.take_folder import MARKER, release, reserve_take_folder
from app.main import main

REPO = Path(__file__).resolve().parents[2]


def record(cwd: Path, *args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "app", "record", "--port", "xmodalsim://demo?sensors=2",
                             "--out", "race", "--duration", "2", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONPATH=str(REPO)))


def test_two_recorders_into_one_name_keep_every_take_and_export_they_report(tmp_path):
    first = record(tmp_path)
    time.sleep(0.3)
    second = record(tmp_path)
    reported = []
    for proc in (first, second):
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        reported += [line.split(": ", 1)[1] for line in out.splitlines() if line.startswith(("export: ", "raw log: "))]
    assert len(reported) == 6  # a raw log and two exports each
    for name in reported:
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert len({Path(name).parent for name in reported}) == 2
    assert not list(tmp_path.glob(f"race*/{MARKER}"))  # reservations released when the takes ended


def test_a_take_folder_is_reserved_once(tmp_path):
    assert reserve_take_folder(tmp_path / "t") == tmp_path / "t"
    assert reserve_take_folder(tmp_path / "t") == tmp_path / "t-2"  # still empty but reserved by the first
    (tmp_path / "u").mkdir()
    assert reserve_take_folder(tmp_path / "u") == tmp_path / "u"  # an empty folder is taken as it is
    for name in ("t", "t-2", "u"):
        release(tmp_path / name)


def test_a_symlinked_writer_lock_is_refused_and_its_target_untouched(tmp_path, capsys):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    library = tmp_path / "lib"
    library.mkdir()
    (library / ".writer.lock").symlink_to(target)
    with pytest.raises(MotionFileError, match="symbolic link"):
        with library_writer(library):
            pass
    assert target.read_text() == "keep me"
    (tmp_path / "in").mkdir()
    assert main(["index", str(tmp_path / "in"), "--out", str(library)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ".writer.lock" in err[0], err
    assert target.read_text() == "keep me"


def test_a_fifo_writer_lock_is_refused_at_once(tmp_path):
    library = tmp_path / "lib"
    library.mkdir()
    os.mkfifo(library / ".writer.lock")
    with pytest.raises(MotionFileError, match="not a regular file"):
        with library_writer(library):
            pass


def _wait_for(predicate, seconds=120.0):
    deadline = time.monotonic() + seconds
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def test_a_sigkilled_recorder_leaves_no_reservation_that_outlives_it(tmp_path):
    """Killed with SIGKILL mid-take: its marker stays behind, and the next recorder into the same name
    must tell it from a live one (the kernel dropped the dead one's lock): the dead take keeps its
    folder and files, loses the stale marker, and the new take goes to race-2."""
    first = record(tmp_path, "--duration", "60")
    log = tmp_path / "race" / "race.xbus"
    _wait_for(lambda: log.is_file() and log.stat().st_size > 0 or first.poll() is not None)
    assert first.poll() is None, first.communicate()
    first.kill()
    first.communicate(timeout=30)
    assert (tmp_path / "race" / MARKER).exists()  # what SIGKILL leaves
    assert reserve_take_folder(tmp_path / "race") == tmp_path / "race-2"
    release(tmp_path / "race-2")
    assert not (tmp_path / "race" / MARKER).exists() and log.is_file()


_HOLD = ("import sys, time; from app.io.mtx.take_folder import reserve_take_folder; "
         "print(reserve_take_folder(sys.argv[1]), flush=True); time.sleep(600)")


def test_a_folder_reserved_by_a_dead_recorder_is_reserved_again_but_a_live_one_is_not(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(tmp_path / "t")], stdout=subprocess.PIPE,
                              text=True, env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert holder.stdout.readline().strip() == str(tmp_path / "t")
    assert reserve_take_folder(tmp_path / "t") == tmp_path / "t-2"  # alive: never shared
    release(tmp_path / "t-2")
    holder.kill()
    holder.communicate(timeout=30)
    assert (tmp_path / "t" / MARKER).exists() and not (tmp_path / "t-3").exists()
    assert reserve_take_folder(tmp_path / "t") == tmp_path / "t"  # dead, nothing recorded: free again
    assert [p.name for p in (tmp_path / "t").iterdir()] == [MARKER]
    release(tmp_path / "t")
    assert not list((tmp_path / "t").iterdir())
