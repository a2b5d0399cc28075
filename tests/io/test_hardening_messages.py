"""Round two of the hardening issue, defect 10: one line, the right file, no numpy warnings on success."""

from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest

from app.main import main


def one_line(capsys, args, name: str) -> str:
    assert main([str(a) for a in args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and len(err[0]) <= 300 and name in err[0], err
    return err[0]


def test_a_newline_in_a_path_gives_one_line(tmp_path, capsys):
    path = tmp_path / "two\nlines.c3d"
    path.write_bytes(b"not a c3d file at all" * 20)
    one_line(capsys, ["info", path], "lines.c3d")


def test_a_long_path_gives_a_short_message_ending_in_the_file_name(tmp_path, capsys):
    folder = tmp_path
    for k in range(6):
        folder = folder / (f"{k}" * 60)
    folder.mkdir(parents=True)
    path = folder / "damaged.c3d"
    path.write_bytes(b"\0" * 600)
    assert len(str(path)) > 240
    line = one_line(capsys, ["info", path], "damaged.c3d")
    assert "damaged.c3d:" in line


def test_a_short_asf_root_order_names_the_asf(shared_data, tmp_path, capsys):
    asf = (shared_data / "hdm05/asf/HDM_dg.asf").read_text().replace("order TX TY TZ RX RY RZ", "order TX TY", 1)
    (tmp_path / "HDM_dg.asf").write_text(asf)
    shutil.copy(shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc", tmp_path)
    one_line(capsys, ["info", tmp_path / "HDM_dg_06-03_03_120.amc"], "HDM_dg.asf")


@pytest.mark.parametrize("field, value", [("POINT:SCALE", float("inf"))])
def test_a_c3d_scale_that_makes_every_coordinate_infinite_is_refused(shared_data, tmp_path, capsys, field, value):
    import struct
    from test_hardening_values import param_offset
    data = bytearray((shared_data / "c3d_misc/03_rolling.c3d").read_bytes())
    offset = param_offset(bytes(data), *field.split(":"))
    data[offset:offset + 4] = struct.pack("<f", value)
    (tmp_path / "s.c3d").write_bytes(bytes(data))
    one_line(capsys, ["info", tmp_path / "s.c3d"], field)


def test_an_asf_length_unit_of_1e_300_is_refused(shared_data, tmp_path, capsys):
    asf = (shared_data / "hdm05/asf/HDM_dg.asf").read_text()
    import re
    (tmp_path / "HDM_dg.asf").write_text(re.sub(r"length [0-9.]+", "length 1e-300", asf, count=1))
    shutil.copy(shared_data / "hdm05/amc/HDM_dg_06-03_03_120.amc", tmp_path)
    one_line(capsys, ["info", tmp_path / "HDM_dg_06-03_03_120.amc"], "length unit")


def test_numpy_warnings_of_a_successful_run_are_not_printed(monkeypatch, capsys):
    import app.commands.info as info

    def gaps_met(args):
        np.nanmean(np.full((3, 2), np.nan), axis=0)  # "Mean of empty slice": gaps, not a problem
        np.array([1.0, np.nan]) / np.array([0.0, 1.0])  # numpy's floating-point warnings are RuntimeWarnings
        warnings.warn("a real note", UserWarning)
        return 0

    monkeypatch.setattr(info, "run", gaps_met)
    assert main(["info", "whatever.c3d"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["xmodal: note: a real note"], err
