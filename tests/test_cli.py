"""The headless command line: info and features on real and synthetic files, and its error messages."""

import csv

import numpy as np
import pytest

from app.core.motion import MarkerMotion, Provenance
from app.io.c3d.file import write_c3d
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
    # two folds by default: each half of the take fitted on the other
    offsets = [float(part.split("ms")[0]) for part in out.split("time offset (fit ")[1:] for part in [part[3:]]]
    assert len(offsets) == 2 and all(abs(o) < 5 for o in offsets)
    assert "scored on the other" in out
    rows = [line for line in out.splitlines() if line.startswith("| left_lower_arm")]
    pitch_rms = float(rows[0].split("|")[2])
    assert pitch_rms < 3.0  # the MTx model's orientation error is ~2° RMS in dynamic phases


@pytest.mark.data
def test_info_on_an_asf_describes_the_skeleton(shared_data, capsys):
    assert main(["info", str(shared_data / "hdm05" / "asf" / "HDM_bd.asf")]) == 0
    out = capsys.readouterr().out
    assert "bones (31)" in out and "lradius" in out and "no motion" in out


@pytest.mark.data
def test_the_vicon_take_gets_its_placements_and_the_units_their_places_by_themselves(shared_data, tmp_path, capsys):
    walk = shared_data / "xsens" / "neura_sparse_walk"
    vicon = walk / "S02-Trial-Walk-1-vicon.c3d"
    assert main(["info", str(vicon)]) == 0
    assert "sensor placements: Vicon segments" in capsys.readouterr().out
    assert main(["export-sensors", str(vicon), "--out", str(tmp_path / "virtual")]) == 0
    names = sorted(p.name for p in (tmp_path / "virtual").iterdir())
    assert len(names) == 9 and "S02-Trial-Walk-1-vicon-left_ankle.txt" in names
    capsys.readouterr()
    assert main(["align", str(walk), str(vicon), "--score-window", "11.19:20.74", "--fit-window", "11.19:15.96"]) == 0
    out = capsys.readouterr().out
    assert "00B40BA5 -> left_lower_leg" in out and "scored on the other 478 frames of 1119-2073" in out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "sensor" not in line]
    assert len(rows) == 9
    assert main(["align", str(walk), str(vicon), "--fit-window", "30:40"]) == 2
    assert "fewer than two frames" in capsys.readouterr().err


def test_a_marker_file_that_fits_no_placements_says_what_they_need(tmp_path, capsys):
    path = tmp_path / "odd.c3d"
    write_c3d(MarkerMotion(np.zeros((30, 2, 3)) + 1.0, ("HEAD", "TOE"), 100.0, Provenance("t", "test")), path)
    assert main(["export-sensors", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "odd.c3d" in err and "fit none of the sensor placements" in err and "MIDPEL" in err


def test_align_with_a_calibration_trial_scores_the_whole_take(capsys):
    from app.io.demo_files import ensure_demo_data
    paths = ensure_demo_data()
    assert main(["align", str(paths.xsens), str(paths.c3d), "--calibration", str(paths.xsens), str(paths.c3d),
                 "--score-window", "2:20"]) == 0
    out = capsys.readouterr().out
    assert "mountings fitted on the calibration trial" in out and "time offset (fit 1)" in out
    rows = [line for line in out.splitlines() if line.startswith("| left_lower_arm")]
    assert float(rows[0].split("|")[2]) < 3.0


def test_features_on_a_partial_sensor_set_say_what_is_missing_and_offer_sensors(tmp_path, capsys):
    """Issue 24, point 7: which sensors the set needs, which the recording has, and --sensors."""
    path = _demo_c3d(tmp_path)
    out = tmp_path / "f.csv"
    assert main(["features", str(path), "--set", "ahat", "--out", str(out), "--sensors", "hip,nose"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and err.count(str(path)) == 1
    assert "need hip, nose" in err and "missing nose: use --sensors hip" in err and "..." not in err
    assert main(["features", str(path), "--set", "ahat", "--out", str(out), "--sensors", "hip,left_lower_leg"]) == 0
    with out.open() as handle:
        header = next(csv.reader(handle))
    assert len(header) == 5 and header[1:3] == ["theta_tilde_hip", "phi_tilde_hip"]


def test_record_help_names_the_simulator_and_a_take_says_it_connects_and_names_units_once(tmp_path, capsys):
    """Issue 24, point 7: nothing said that connecting takes seconds, --help did not name xmodalsim://, and
    a unit named by its device id was written as take-<ID>_<ID>.txt."""
    import re
    with pytest.raises(SystemExit) as done:
        main(["record", "--help"])
    assert done.value.code == 0 and "xmodalsim://demo" in capsys.readouterr().out
    out = tmp_path / "take_cli"
    assert main(["record", "--port", "xmodalsim://demo?sensors=2&rate=50", "--out", str(out),
                 "--duration", "1"]) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].startswith("xmodalsim://demo?sensors=2&rate=50: connecting (")
    names = sorted(p.name for p in out.rglob("*.txt") if "log" not in p.name)
    assert len(names) == 2, names
    for name in names:
        ids = re.findall(r"[0-9A-F]{8}", name)
        assert len(ids) == 1, name  # the device id once
