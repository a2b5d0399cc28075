"""The numbered reproductions of the hardening issue, one test each (15, DTW exactness, is in tests/core).

Commands run as a user runs them (``python -m app`` in a subprocess) where a crash or a hang is the
failure being tested; the others call :func:`app.main.main` in-process.
"""

from __future__ import annotations

import os
import re
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.io.errors import MotionFileError
from app.io.library.catalog import CATALOG_NAME
from app.io.library.lock import library_writer
from app.io.mtx.rawlog import RawLogWriter
from app.io.mtx.recorder import free_take_folder
from app.io.mtx.replay import replay_log
from app.main import main

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "benchmarks"))
from fuzz_corpus import recorder_log  # noqa: E402


def xmodal(*args, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout)


def refused(done: subprocess.CompletedProcess, name: str) -> str:
    """The one error line of a clean refusal naming ``name``."""
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (done.returncode, done.stderr[-500:])
    assert len(lines) == 1 and len(lines[0]) <= 300 and name in lines[0], lines
    return lines[0]


def in_process_refusal(capsys, args, name: str) -> str:
    assert main([str(a) for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and len(err[0]) <= 300 and name in err[0], err
    return err[0]


def c3d_copy(shared_data, tmp_path, edits: dict[int, int], name="s.c3d") -> Path:
    data = bytearray((shared_data / "hdm05/c3d/HDM_dg_06-03_03_120.c3d").read_bytes())
    for offset, value in edits.items():
        data[offset] = value
    path = tmp_path / name
    path.write_bytes(bytes(data))
    return path


def test_1_c3d_parameter_damage_is_refused_and_index_goes_on(shared_data, tmp_path):
    labels_without_dims = c3d_copy(shared_data, tmp_path, {936: 0})  # POINT:LABELS dimensions -> 0
    refused(xmodal("info", labels_without_dims), "s.c3d")
    numeric_as_text = c3d_copy(shared_data, tmp_path, {812 + 6: 0xFF}, "t.c3d")  # POINT:USED type -> -1
    refused(xmodal("info", numeric_as_text), "t.c3d")
    folder = tmp_path / "takes"
    folder.mkdir()
    shutil.copy(labels_without_dims, folder / "bad.c3d")
    shutil.copy(shared_data / "hdm05/c3d/HDM_dg_06-03_03_120.c3d", folder / "good.c3d")
    done = xmodal("index", folder, "--out", tmp_path / "lib", "--sets", "ghat", timeout=600)
    assert done.returncode == 0, done.stderr[-800:]
    assert "1 added" in done.stdout and "1 failed" in done.stdout and "bad.c3d" in done.stdout


def test_2_mvnx_index_far_beyond_the_file_is_refused_without_allocating(shared_data, tmp_path):
    text = (shared_data / "xsens/mvnx/test_mocap.mvnx").read_text(encoding="utf-8")
    path = tmp_path / "big.mvnx"
    path.write_text(text.replace('index="101"', 'index="2147483647"'), encoding="utf-8")
    assert "spans" in refused(xmodal("info", path), "big.mvnx")


def test_3_values_a_file_can_hold_are_refused_not_exit_3(shared_data, tmp_path, capsys):
    amc_src = sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[0]
    asf = shared_data / "hdm05/asf/HDM_dg.asf"
    lines = amc_src.read_text(encoding="latin-1").splitlines()
    root = next(i for i, line in enumerate(lines) if line.startswith("root "))
    nan_root = tmp_path / amc_src.name
    nan_root.write_text("\n".join(lines[:root] + ["root nan 0 0 0 0 0"] + lines[root + 1:]), encoding="latin-1")
    in_process_refusal(capsys, ["info", nan_root, "--skeleton", asf], amc_src.name)
    frame = next(i for i, line in enumerate(lines) if line.strip().isdigit())
    huge = tmp_path / ("x" + amc_src.name)
    huge.write_text("\n".join(lines[:frame] + ["99999999999999999999"] + lines[frame + 1:]), encoding="latin-1")
    in_process_refusal(capsys, ["info", huge, "--skeleton", asf], huge.name)
    opensense = sorted((shared_data / "xsens/opensense").glob("*.txt"))[0]
    rows = opensense.read_text(encoding="latin-1").splitlines()
    head = next(i for i, line in enumerate(rows) if "Mat[1][1]" in line)
    columns = rows[head].split("\t")
    cells = rows[head + 1].split("\t")
    for j in (1, 2, 3):  # the first column of the matrix negated: determinant -1, a reflection
        k = columns.index(f"Mat[{j}][1]")
        cells[k] = str(-float(cells[k]))
    reflected = tmp_path / "reflected.txt"
    reflected.write_text("\n".join(rows[:head + 1] + ["\t".join(cells)] + rows[head + 2:head + 60]), "latin-1")
    assert "determinant" in in_process_refusal(capsys, ["info", reflected], "reflected.txt")
    mvnx = (shared_data / "xsens/mvnx/Meri-020.mvnx").read_text(encoding="utf-8")
    utf1 = tmp_path / "utf1.mvnx"
    utf1.write_text(mvnx.replace('encoding="UTF-8"', 'encoding="UTF-1"', 1), encoding="utf-8")
    in_process_refusal(capsys, ["info", utf1], "utf1.mvnx")


def test_3b_nan_in_the_asf_names_the_asf(shared_data, tmp_path, capsys):
    amc = sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[0]
    text = (shared_data / "hdm05/asf/HDM_dg.asf").read_text(encoding="latin-1")
    asf = tmp_path / "nan.asf"
    asf.write_text(re.sub(r"direction [^\n]*", "direction nan 0 0", text, count=1), encoding="latin-1")
    # test 5 of the issue: good.amc with nan.asf must blame the ASF
    assert "nan.asf" in in_process_refusal(capsys, ["info", amc, "--skeleton", asf], "nan.asf")


def test_4_no_warnings_before_the_error_and_long_tokens_quoted_short(shared_data, tmp_path):
    amc_src = sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[0]
    lines = amc_src.read_text(encoding="latin-1").splitlines()
    root = next(i for i, line in enumerate(lines) if line.startswith("root "))
    path = tmp_path / amc_src.name
    path.write_text("\n".join(lines[:root] + ["root " + "7" * 2_000_000 + " 0 0 0 0 0"] + lines[root + 1:]),
                    encoding="latin-1")
    line = refused(xmodal("info", path, "--skeleton", shared_data / "hdm05/asf/HDM_dg.asf"), amc_src.name)
    assert "Warning" not in line and max(len(q) for q in line.split("'")[1::2]) <= 40


def test_5_a_damaged_library_is_named_not_the_query(shared_data, tmp_path, capsys):
    lib, query = small_library(shared_data, tmp_path)
    store = lib / "features" / "ghat.g1.npy"
    data = bytearray(store.read_bytes())
    data[200:264] = b"\xff\xff\xc0\x7f" * 16  # a NaN block
    store.write_bytes(bytes(data))
    line = in_process_refusal(capsys, ["query", query, "--library", lib, "--set", "ghat", "-k", "2"], "lib")
    assert "library damaged" in line and query.name not in line


def small_library(shared_data, tmp_path) -> tuple[Path, Path]:
    docs = tmp_path / "docs"
    (docs / "asf").mkdir(parents=True)
    for path in sorted((shared_data / "hdm05/cut_amc").rglob("HDM_dg_*.amc"))[:2]:
        shutil.copy(path, docs / path.name)
    shutil.copy(shared_data / "hdm05/asf/HDM_dg.asf", docs / "asf")
    assert main(["index", str(docs), "--out", str(tmp_path / "lib"), "--sets", "ghat", "--quiet"]) == 0
    return tmp_path / "lib", sorted(docs.glob("*.amc"))[0]


def frames_of(log: bytes) -> list[tuple[int, int]]:
    """(start, end) of every frame of a clean log."""
    out, pos = [], 0
    while pos < len(log):
        end = pos + 4 + log[pos + 3] + 1
        out.append((pos, end))
        pos = end
    return out


@pytest.mark.parametrize("bus_id, mid", [(0xF1, 0xBE), (0xFF, 0x32)])
def test_6_a_false_start_inside_a_corrupted_frame_never_swallows_the_next_frame(tmp_path, bus_id, mid):
    """(F1, BE): no frame this log can hold; (FF, 32): an MTData of the right size that would swallow
    the start of the next, intact frame."""
    log = bytearray(recorder_log(3, 50))
    frames = frames_of(bytes(log))
    (a, b), (c, _) = frames[10], frames[11]
    mtdata_size = b - a - 5
    length = (c + 31) - (a + 8 + 4) - 1 if mid == 0xBE else mtdata_size  # runs into the next frame
    log[a + 8:a + 12] = bytes((0xFA, bus_id, mid, length))
    end = a + 8 + 4 + length + 1
    assert end > c
    # make the false candidate pass its checksum by chance, using a byte of the corrupted frame
    log[a + 12] = (log[a + 12] - sum(log[a + 9:end])) & 0xFF
    assert sum(log[a + 9:end]) & 0xFF == 0  # the false start is checksum-valid
    path = tmp_path / "take.xbus"
    path.write_bytes(bytes(log))
    report = replay_log(path).report
    assert report.samples == 49  # every intact frame; only the corrupted one is lost
    assert report.dropped == 1


def test_7_a_duplicated_block_is_reported_and_dropped_not_read_as_a_wrap(tmp_path):
    log = recorder_log(3, 200)
    frames = frames_of(log)
    block = log[frames[50][0]:frames[80][0]]
    path = tmp_path / "take.xbus"
    path.write_bytes(log[:frames[120][0]] + block + log[frames[120][0]:])
    report = replay_log(path).report
    assert (report.samples, report.dropped, report.duplicates) == (200, 0, 30)
    assert any("duplicated samples" in line for line in report.lines())


@pytest.mark.parametrize("case", ["1", "2", "3", "4", "5"])
def test_8_mtdata2_logs_replay_without_a_configuration(shared_data, case):
    folder = shared_data / "xsens" / "mtdata2" / case
    result = replay_log(folder / "output.bin")
    golden = (folder / "output.golden").read_text()
    assert result.report.samples == golden.count("PacketCounter:")
    counters = [int(line) for line in golden.split("PacketCounter:")[1:] for line in [line.split()[0]]]
    track = result.recording.sensors[0]
    np.testing.assert_array_equal(track.counter, counters)
    compared = 0
    for name, field in (("Acceleration", "acc"), ("RateOfTurn", "gyr"), ("MagneticField", "mag")):
        label = re.compile(rf"\n{name}\([A-Za-z0-9]+\):\n")
        for k, block in enumerate(golden.split("PacketCounter:")[1:]):
            match = label.search(block)
            if match:
                expected = [float(v.split(":")[1]) for v in block[match.end():].split()[:3]]
                np.testing.assert_allclose(getattr(track, field)[k], expected, rtol=1e-6, atol=1e-9)
                compared += 1
    assert compared or "Acceleration" not in golden


def test_9_record_never_overwrites_a_take(tmp_path):
    take = tmp_path / "take"
    take.mkdir()
    (take / "take.xbus").write_bytes(b"first take")
    assert free_take_folder(take) == tmp_path / "take-2"
    with pytest.raises(MotionFileError, match="not overwritten"):
        RawLogWriter(take / "take.xbus", b"")
    assert (take / "take.xbus").read_bytes() == b"first take"


def test_10_a_second_index_says_who_writes_the_library(shared_data, tmp_path, capsys):
    lib, _ = small_library(shared_data, tmp_path)
    with library_writer(lib):
        line = in_process_refusal(capsys, ["index", tmp_path / "docs", "--out", lib], "lib")
        assert f"pid {os.getpid()}" in line
    assert main(["index", str(tmp_path / "docs"), "--out", str(lib), "--quiet"]) == 0


@pytest.mark.parametrize("damage", ["truncate", "bytes", "generation", "npy header"])
def test_11_a_damaged_library_is_refused_then_repaired_by_index(shared_data, tmp_path, capsys, damage):
    lib, query = small_library(shared_data, tmp_path)
    catalog = lib / CATALOG_NAME
    if damage == "truncate":
        catalog.write_bytes(catalog.read_bytes()[:1500])
    elif damage == "bytes":
        data = bytearray(catalog.read_bytes())
        data[100:140] = b"\x13" * 40
        catalog.write_bytes(bytes(data))
    elif damage == "generation":
        db = sqlite3.connect(catalog)
        with db:
            db.execute("UPDATE meta SET value = 'abc' WHERE key = 'generation'")
        db.close()
    else:
        store = lib / "features" / "ghat.g1.npy"
        store.write_bytes(b"\x93NUMPY\x01\x00v\x00{'descr': '<f4', 'fortran_" + store.read_bytes()[40:])
    query_args = ["query", query, "--library", lib, "--set", "ghat", "-k", "2"]
    line = in_process_refusal(capsys, query_args, "lib")
    assert "library damaged" in line and "run xmodal index again" in line
    assert main(["index", str(tmp_path / "docs"), "--out", str(lib), "--sets", "ghat", "--quiet"]) == 0
    assert main([str(a) for a in query_args]) == 0


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
def test_12_a_fifo_is_refused_at_once(tmp_path):
    for name in ("f.c3d", "f.amc", "f.txt", "f.mvnx"):
        os.mkfifo(tmp_path / name)
        assert "FIFO" in refused(xmodal("info", tmp_path / name, timeout=60), name)
    os.mkfifo(tmp_path / "f.xbus")
    refused(xmodal("replay", tmp_path / "f.xbus", "--out", tmp_path / "out", timeout=60), "f.xbus")


def test_13_features_of_inputs_with_the_same_stem_are_all_written(shared_data, tmp_path):
    src = shared_data / "hdm05/c3d/HDM_dg_06-03_03_120.c3d"
    for folder in ("A", "B"):
        (tmp_path / folder).mkdir()
        shutil.copy(src, tmp_path / folder / "x.c3d")
    inputs = [str(tmp_path / "A/x.c3d"), str(tmp_path / "B/x.c3d"), "--set", "ahat"]
    assert main(["features", *inputs, "--out", str(tmp_path / "f.npz")]) == 0
    with np.load(tmp_path / "f.npz") as stored:
        assert {"A-x", "B-x"} <= set(stored.files)
    assert main(["features", *inputs, "--out", str(tmp_path / "f.csv")]) == 0
    assert (tmp_path / "f-A-x.csv").is_file() and (tmp_path / "f-B-x.csv").is_file()


def test_14_the_benchmark_library_is_kept_per_data_folder(shared_data, tmp_path):
    from app.experiments.hdm05.benchmark import benchmark_library_folder, build_database
    copy = tmp_path / "hdm05-copy"
    (copy / "cut_amc" / "squat1Reps").mkdir(parents=True)
    shutil.copytree(shared_data / "hdm05/asf", copy / "asf")
    for path in sorted((shared_data / "hdm05/cut_amc/squat1Reps").glob("HDM_bd_*.amc"))[:2]:
        shutil.copy(path, copy / "cut_amc/squat1Reps" / path.name)
    assert benchmark_library_folder(shared_data / "hdm05", tmp_path) != benchmark_library_folder(copy, tmp_path)
    lib = tmp_path / "lib"
    build_database(copy, lib)
    twin = tmp_path / "twin"
    shutil.copytree(copy, twin)
    with pytest.raises(MotionFileError, match="from outside"):
        build_database(twin, lib)
