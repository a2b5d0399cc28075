"""Round two of the hardening issue, defects 6-9: values from outside checked before use, one line each.

Every case is a subprocess running ``python -m app`` with its address space limited (so an allocation
sized by a value shows as a failure, not a swapping machine) and the refusal must be exit 2 with one
line naming the file or argument and the field.
"""

from __future__ import annotations

import json
import os
import resource
import struct
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import fuzz_values  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def xmodal(*args, timeout=90) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout, preexec_fn=_limit_memory, env=dict(os.environ, PYTHONPATH=str(REPO)))


def refused(done: subprocess.CompletedProcess, *names: str) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (done.returncode, done.stderr[-400:])
    assert len(lines) == 1 and len(lines[0]) <= 300, lines
    for name in names:
        assert name in lines[0], (name, lines[0])
    return lines[0]


def param_offset(data: bytes, group: str, name: str) -> int:
    """Byte offset of the first value of parameter GROUP:NAME in an Intel C3D file (the fuzz benchmark's
    parameter walk, which edits the same fields)."""
    assert data[(data[0] - 1) * 512 + 3] == 84, "Intel floats expected"
    return fuzz_values.param_offset(data, group, name)


@pytest.mark.parametrize("source, field, value", [
    ("c3d_misc/03_rolling.c3d", "ANALOG:RATE", 1e9),
    ("hdm05/c3d/HDM_dg_06-03_03_120.c3d", "POINT:RATE", 0.001),
    ("hdm05/c3d/HDM_dg_06-03_03_120.c3d", "POINT:RATE", float("inf")),
])
def test_c3d_rates_are_refused_before_anything_is_sized_by_them(shared_data, tmp_path, source, field, value):
    data = bytearray((shared_data / source).read_bytes())
    offset = param_offset(bytes(data), *field.split(":"))
    data[offset:offset + 4] = struct.pack("<f", value)
    path = tmp_path / "rate.c3d"
    path.write_bytes(bytes(data))
    refused(xmodal("info", path), "rate.c3d", field)


def _mtmanager(shared_data, tmp_path, edit) -> Path:
    lines = (shared_data / "xsens/neura_sparse_walk/S02-Trial-Walk-1-000_00B40B91.txt").read_text().splitlines()[:300]
    path = tmp_path / "unit_00B40B91.txt"
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


@pytest.mark.parametrize("case", ["constant SampleTimeFine", "1e300Hz", "-100Hz", "0Hz"])
def test_mtmanager_rates_are_refused_not_misread(shared_data, tmp_path, case):
    if case == "constant SampleTimeFine":
        def edit(lines):
            return [ln for ln in lines if "Update Rate" not in ln][:5] + \
                [ln.replace(",,", ",5,", 1) for ln in lines[6:]]
        field = "SampleTimeFine"
    else:
        def edit(lines):
            return [ln.replace("100.0Hz", case) for ln in lines]
        field = "Update Rate"
    refused(xmodal("info", _mtmanager(shared_data, tmp_path, edit)), "unit_00B40B91.txt", field)


@pytest.mark.parametrize("rate", ["0Hz", "-60Hz", "1e300Hz"])
def test_dot_output_rates_are_refused(shared_data, tmp_path, rate):
    source = shared_data / "xsens/dot/Pelvis_20210820_202113_836.csv"
    path = tmp_path / "Pelvis_dot.csv"
    path.write_text(source.read_text().replace("OutputRate:,60Hz", f"OutputRate:,{rate}"))
    refused(xmodal("info", path), "Pelvis_dot.csv", "OutputRate")


def test_a_dot_file_with_a_constant_sample_time_and_no_rate_is_refused(shared_data, tmp_path):
    """Issue 22, defect 7: constant SampleTimeFine and no OutputRate header (ZeroDivisionError before)."""
    source = shared_data / "xsens/dot/Pelvis_20210820_202113_836.csv"
    lines = source.read_text().splitlines()[:200]
    header = next(k for k, line in enumerate(lines) if line.startswith("PacketCounter"))
    body = []
    for line in lines[header + 1:]:
        cells = line.split(",")
        cells[1] = "1000"
        body.append(",".join(cells))
    path = tmp_path / "Pelvis_dot.csv"
    path.write_text("\n".join([ln for ln in lines[:header] if not ln.startswith("OutputRate")] + [lines[header]]
                              + body) + "\n")
    refused(xmodal("info", path), "Pelvis_dot.csv", "SampleTimeFine")


def _mvnx(path: Path, sensors: str, index: str = "0") -> Path:
    frame = (f"<frame index='{index}' type='normal'><sensorOrientation>1 0 0 0 1 0 0 0</sensorOrientation>"
             "<sensorAcceleration>0 0 9.81 0 0 9.81</sensorAcceleration></frame>")
    path.write_text(f"<mvnx><subject frameRate='60'><sensors>{sensors}</sensors><frames>{frame}</frames>"
                    "</subject></mvnx>", encoding="utf-8")
    return path


@pytest.mark.parametrize("sensors, index, field", [
    ("<sensor/><sensor label='Pelvis'/>", "0", "no name"),
    (f"<sensor label='{'L' * 200}'/><sensor label='{'L' * 200}'/>", "0", "sensor label"),
    ("<sensor label='Pelvis'/><sensor label='Pelvis'/>", "0", "twice"),
    ("<sensor label='Pelvis'/><sensor label='Head'/>", "¹", "frame index"),
])
def test_mvnx_labels_and_indices_are_refused_with_one_short_line(tmp_path, sensors, index, field):
    refused(xmodal("info", _mvnx(tmp_path / "m.mvnx", sensors, index)), "m.mvnx", field)


PLACEMENT = (REPO / "resources/placements/hdm05_bones.toml").read_text()
MARKERS = (REPO / "resources/placements/hdm05_markers.toml").read_text()


@pytest.mark.parametrize("text, field", [
    (PLACEMENT.replace("along = 0.0\n", "along = 0.0\nmounting_deg = 5\n", 1), "mounting_deg"),
    (PLACEMENT.replace("along = 0.0\n", "along = 0.0\nmounting_deg = \"abc\"\n", 1), "mounting_deg"),
    (PLACEMENT.replace("along = 0.0\n", "along = 0.0\nmounting_deg = [[1], [2], [3]]\n", 1), "mounting_deg"),
    (PLACEMENT.replace("along = 0.0\n", "along = 0.0\nmounting_deg = { a = 1 }\n", 1), "mounting_deg"),
    (PLACEMENT.replace("along = 0.0\n", "along = 0.0\nmounting_deg = [nan, 0, 0]\n", 1), "mounting_deg"),
    (MARKERS.replace("origin = ", "origin_weights = \"ab\"\norigin = ", 1), "origin_weights"),
    (MARKERS.replace("origin = ", "origin_weights = 5\norigin = ", 1), "origin_weights"),
    (PLACEMENT.replace("order = [", "order = 5\n#", 1), "order"),
    (PLACEMENT.replace("order = [\"hip\",", "order = [\"hip\", \"hip\",", 1), "order"),
    ("placement = 5\n", "[placement]"),
    ("[placement]\nkind = \"bones\"\n[sensors]\nname = \"hip\"\n", "sensors"),
    (PLACEMENT.replace("along = 0.0", "along = \"x\"", 1), "along"),
    (PLACEMENT.replace("local = [0.0, 1.0, 0.0]", "local = [0.0, 0.0, 0.0]", 1), "local"),
    ("a = " + "[" * 3000 + "]" * 3000 + "\n", "nests"),
])
def test_placement_toml_types_are_refused_naming_the_placement_file(shared_data, tmp_path, text, field):
    placements = tmp_path / "p.toml"
    placements.write_text(text)
    amc = shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc"
    refused(xmodal("export-sensors", amc, "--out", tmp_path / "out", "--placements", placements), "p.toml", field)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, field", [
    ("sensors = 5\n", "sensors"),
    ("sensors = " + "[" * 5000 + "]" * 5000 + "\n", "nests"),
    ("[[sensors]]\ndevice_id = \"00B40B91\"\nname = \"hip\\nx\"\n", "control character"),
])
def test_mapping_toml_types_are_refused(shared_data, tmp_path, text, field):
    mapping = tmp_path / "m.toml"
    mapping.write_text(text)
    walk = shared_data / "xsens/neura_sparse_walk/S02-Trial-Walk-1-000_00B40B91.txt"
    refused(xmodal("export-sensors", walk, "--out", tmp_path / "out", "--mapping", mapping), "m.toml", field)


@pytest.mark.parametrize("args, option", [
    (["export-sensors", "F", "--out", "O", "--rate", "-5"], "--rate"),
    (["export-sensors", "F", "--out", "O", "--rate", "nan"], "--rate"),
    (["export-sensors", "F", "--out", "O", "--rate", "inf"], "--rate"),
    (["export-sensors", "F", "--out", "O", "--rate", "1e9"], "--rate"),
    (["export-sensors", "F", "--out", "O", "--rate", "0"], "--rate"),
    (["features", "F", "--set", "ghat", "--out", "O", "--rate", "1e-300"], "--rate"),
    (["record", "--port", "P", "--out", "O", "--rate", "1e-300"], "--rate"),
    (["record", "--port", "P", "--out", "O", "--rate", "0"], "--rate"),
    (["record", "--port", "P", "--out", "O", "--duration", "nan"], "--duration"),
    (["simulate-mtx", "--rate", "0"], "--rate"),
    (["recognize", "--library", "L", "--set", "ghat", "--window", "nan", "F"], "--window"),
    (["evaluate", "--out", "O", "--top", "-3"], "--top"),
    (["evaluate", "--out", "O", "--workers", "0"], "--workers"),
    (["demo", "--seed", "-1"], "--seed"),
    (["query", "--library", "L", "--set", "ghat", "--excerpts", "-k", str(10**12), "F"], "-k"),
    (["query", "--library", "L", "--set", "ghat", "-k", "0", "F"], "-k"),
    (["query", "--library", "L", "--set", "ghat", "--band", "-1", "F"], "--band"),
    (["query", "--library", "L", "--set", "ghat", "--feedback-weight", "nan", "F"], "--feedback-weight"),
    (["query", "--library", "L", "--set", "ghat", "--feedback-weight", "inf", "F"], "--feedback-weight"),
    (["query", "--library", "L", "--set", "ghat", "--feedback-weight", "1e308", "F"], "--feedback-weight"),
    (["index", "F", "--out", "L", "--rate", "nan"], "--rate"),
    (["index", "F", "--out", "L", "--rate", "-5"], "--rate"),
    (["index", "F", "--out", "L", "--rate", "0"], "--rate"),
    (["index", "F", "--out", "L", "--rate", "inf"], "--rate"),
    (["index", "F", "--out", "L", "--rate", "1e9"], "--rate"),
])
def test_command_line_numbers_out_of_range_are_refused_naming_the_option(tmp_path, capsys, args, option):
    from app.main import main
    assert main([str(tmp_path / a) if a in ("F", "O", "L") else a for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"xmodal: error: {option}:"), err
    assert not list(tmp_path.iterdir())  # refused before anything was written


@pytest.mark.parametrize("query", ["rate=inf", "rate=1e9", "rate=0", "motion=" + ",".join(["walk"] * 2000)])
def test_simulator_url_values_are_refused_at_once(tmp_path, query):
    done = xmodal("record", "--port", f"xmodalsim://demo?{query}", "--out", tmp_path / "t", "--duration", "2",
                  timeout=60)
    refused(done, "xmodalsim://demo", query.split("=")[0])


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    from app.io.cluster.ranking import dask_client
    from app.io.errors import MotionFileError
    with pytest.raises(MotionFileError, match="--scheduler"):
        with dask_client("tcp://127.0.0.1:9"):
            pass


@pytest.mark.parametrize("change, key", [
    ({"measured": 5}, "measured"),
    ({"options": {"speed": float("nan")}}, "speed"),
    ({"options": {"speed": [1]}}, "speed"),
    ({"offset_s": "abc"}, "offset_s"),
    ({"offset_s": 1e308}, "offset_s"),
    ({"camera": {"position": [1, 2, 3], "focal_point": [0, 0, 0], "up": [0, 0, 0]}}, "up"),
])
def test_session_file_values_are_refused_naming_the_key(tmp_path, change, key):
    from app.state.session_file import read_session_file
    path = tmp_path / "s.xmodal.json"
    path.write_text(json.dumps({"format": "xmodal-session", "version": 1, "primary": "/x.c3d", **change}))
    with pytest.raises(ValueError, match=key):
        read_session_file(path)


@pytest.mark.parametrize("kind", ["fifo", "deep"])
def test_session_files_that_would_hang_are_refused_at_once(tmp_path, kind):
    from app.state.session_file import read_session_file
    path = tmp_path / "s.xmodal.json"
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.write_text("[" * 200_000 + "]" * 200_000)
    with pytest.raises(ValueError, match="s.xmodal.json"):
        read_session_file(path)
