"""The headless command line: info and features on real and synthetic files, and its error messages."""

import csv

import numpy as np
import pytest

from app.core.motion import MarkerMotion, Provenance
from app.io.c3d import write_c3d
from app.io.placements import builtin_placements
from app.main import main


def _demo_c3d(tmp_path):
    """A small C3D with the 41 HDM05 markers, standing still with one gap."""
    labels = builtin_placements("markers").sensors[0].markers  # just to prove the names resolve
    assert labels
    import tomllib

    from app.paths import resource
    names = tomllib.loads(resource("markersets", "hdm05_41.toml").read_text())["markerset"]["labels"]
    rng = np.random.default_rng(0)
    base = rng.normal(0, 0.3, (len(names), 3)) + [0, 0, 1.0]
    pos = np.repeat(base[None], 60, axis=0)
    pos[10:15, 3] = np.nan
    path = tmp_path / "still.c3d"
    write_c3d(MarkerMotion(pos, tuple(names), 120.0, Provenance("t", "test")), path)
    return path


def test_info_describes_a_file(tmp_path, capsys):
    path = _demo_c3d(tmp_path)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "60 at 120 Hz" in out and "markers (41)" in out and "gaps:" in out and "RBHD" in out


def test_features_csv_has_time_and_named_columns(tmp_path):
    path = _demo_c3d(tmp_path)
    out = tmp_path / "f.csv"
    assert main(["features", str(path), "--set", "ahat", "--out", str(out)]) == 0
    with out.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:3] == ["time", "theta_tilde_hip", "phi_tilde_hip"] and len(rows[0]) == 11
    assert len(rows) == 61 and float(rows[2][0]) == pytest.approx(1 / 120)


def test_features_npz_holds_one_matrix_per_file(tmp_path):
    path = _demo_c3d(tmp_path)
    out = tmp_path / "f.npz"
    assert main(["features", str(path), "--set", "a", "--out", str(out)]) == 0
    data = np.load(out)
    assert data["still"].shape == (60, 15) and list(data["names"])[0] == "a_hip_x"
    # A still body: the accelerometers read gravity only, where markers are present.
    norms = np.linalg.norm(data["still"][:, :3], axis=1)
    assert np.allclose(norms[np.isfinite(norms)], 9.81, atol=1e-3)


def test_errors_name_the_file_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "broken.c3d"
    bad.write_bytes(b"not a c3d file at all" * 10)
    assert main(["info", str(bad)]) == 2
    assert "broken.c3d" in capsys.readouterr().err
    text = tmp_path / "notes.txt"
    text.write_text("hello\nworld\n")
    assert main(["features", str(text), "--set", "a", "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert "notes.txt" in err and "not a motion file" in err
    assert main(["info", str(tmp_path / "missing.c3d")]) == 2
    assert "no such file" in capsys.readouterr().err


@pytest.mark.data
def test_every_kind_of_real_file_gives_features(shared_data, tmp_path):
    files = [shared_data / "hdm05" / "c3d" / "HDM_dg_06-03_03_120.c3d",
             shared_data / "hdm05" / "amc" / "HDM_dg_06-03_03_120.amc"]
    out = tmp_path / "f.npz"
    assert main(["features", *map(str, files), "--set", "ghat", "--out", str(out)]) == 0
    data = np.load(out)
    # both inputs share a stem: each is stored, named with its folder in front
    c3d, amc = data["c3d-HDM_dg_06-03_03_120"], data["amc-HDM_dg_06-03_03_120"]
    assert c3d.shape[1] == 10 and amc.shape == (202, 10)
    assert main(["features", str(files[1]), "--set", "ghat", "--out", str(tmp_path / "amc.csv")]) == 0
    amc = np.genfromtxt(tmp_path / "amc.csv", delimiter=",", skip_header=1)[:, 1:]
    assert amc.shape == (202, 10) and np.isfinite(amc).all()
    walk = shared_data / "xsens" / "neura_sparse_walk"
    assert main(["features", str(walk), "--set", "ghat", "--mapping", "neura_sparse",
                 "--out", str(tmp_path / "walk.csv")]) == 2  # no lower arms in that trial: a clear error


def test_align_finds_the_simulated_units_on_the_demo_take(capsys):
    from app.io.demo_files import ensure_demo_data
    paths = ensure_demo_data()
    assert main(["align", str(paths.xsens), str(paths.c3d)]) == 0
    out = capsys.readouterr().out
    offset_ms = float(out.split("time offset:")[1].split("ms")[0])
    assert abs(offset_ms) < 5
    rows = [line for line in out.splitlines() if line.startswith("| left_lower_arm")]
    pitch_rms = float(rows[0].split("|")[2])
    assert pitch_rms < 3.0  # the MTx model's orientation error is ~2° RMS in dynamic phases


@pytest.mark.data
def test_info_on_an_asf_describes_the_skeleton(shared_data, capsys):
    assert main(["info", str(shared_data / "hdm05" / "asf" / "HDM_bd.asf")]) == 0
    out = capsys.readouterr().out
    assert "bones (31)" in out and "lradius" in out and "no motion" in out
