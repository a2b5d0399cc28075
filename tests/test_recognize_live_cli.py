"""xmodal recognize --port: the running class ranking, live from a device (the demo device here)."""

from pathlib import Path

import pytest

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d
from app.main import main

CLASSES = ("squat", "jumping_jack", "rotate_arms")


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("live") / "clips"
    for number, motion_class in enumerate(CLASSES, 1):
        (root / motion_class).mkdir(parents=True)
        write_c3d(generate_clip(motion_class, seed=number, duration=8.0).markers,
                  root / motion_class / f"{motion_class}_{number}.c3d")
    lib = root.parent / "lib"
    assert main(["index", str(root), "--out", str(lib), "--quiet"]) == 0
    return lib


def test_recognize_from_the_demo_device_prints_a_line_per_step_with_the_performed_class(library, capsys):
    assert main(["recognize", "--port", "xmodalsim://demo?motion=jumping_jack", "--library", str(library),
                 "--set", "a", "--duration", "4"]) == 0
    captured = capsys.readouterr()
    assert "recognising live from xmodalsim://demo" in captured.err and "3 s every 0.5 s" in captured.err
    lines = [line.split() for line in captured.out.splitlines()]
    times = [float(x[0]) for x in lines]
    assert len(lines) >= 6 and times == [0.5 * (k + 1) for k in range(len(lines))]  # every step, none skipped
    scores = [float(x[3]) for x in lines]
    assert all(s >= 0 for s in scores)
    tops = [x[2] for x in lines]
    assert tops.count("jumping_jack") > len(tops) / 2, tops


@pytest.mark.parametrize("args, says", [
    (["--port", "xmodalsim://demo?motion=moonwalk"], "unknown motion class 'moonwalk'"),
    (["some.c3d", "--port", "xmodalsim://demo"], "either a FILE"),
    ([], "either a FILE"),
])
def test_recognize_refuses_bad_input_in_one_line(library, capsys, args, says):
    assert main(["recognize", *args, "--library", str(library), "--set", "a", "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err


@pytest.fixture
def walk(shared_data) -> Path:
    folder = shared_data / "xsens" / "neura_sparse_walk"
    if not folder.is_dir():
        pytest.skip(f"the Neura Sparse walk is not in {shared_data}")
    return folder


def test_recognize_replays_a_real_xsens_trial_through_the_device_path_every_step(library, walk, capsys):
    """The 25 s walk at 4x: every 0.5 s step of the recording printed once, on its three units (no arms)."""
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    assert main(["recognize", "--replay", str(walk), "--mapping", str(mapping), "--level", "--speed", "4",
                 "--library", str(library), "--set", "ahat"]) == 0
    captured = capsys.readouterr()
    assert "replaying" in captured.err and "(25.0 s at 4x)" in captured.err
    assert "3 units: hip, left_lower_leg, right_lower_leg; 100 Hz" in captured.err
    times = [float(line.split()[0]) for line in captured.out.splitlines()]
    assert times == [0.5 * (k + 1) for k in range(50)]  # one pass, no step lost or repeated


def test_recognize_a_real_trial_file_ranks_on_its_three_units_levelled(library, walk, capsys):
    """A FILE (no device): the window's query of the walk, hip and shanks levelled, fed whole; 50 steps of 0.5 s."""
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    assert main(["recognize", str(walk), "--mapping", str(mapping), "--level", "--library", str(library),
                 "--set", "ghat"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "sensors hip, left_lower_leg, right_lower_leg only; real units levelled" in out[0]
    assert [float(line.split()[0]) for line in out[1:]] == [0.5 * (k + 1) for k in range(50)]


@pytest.mark.parametrize("args, says", [
    (["{walk}", "--mapping", "{mapping}", "--level", "5"], "--level SECONDS goes with --replay"),
    (["{walk}", "--speed", "2"], "--speed goes with --replay"),
    (["{walk}"], "none of the body places"),
    (["--replay", "{walk}"], "none of the body places"),  # named by device id: needs --mapping
    (["--replay", "{walk}/missing"], "no such file"),
    (["--replay", "{walk}", "--mapping", "{mapping}", "--speed", "5"], "cannot be replayed at 5x its 100 Hz"),
    (["--port", "xmodalsim://demo", "--level"], "--speed and --level go with --replay"),
    (["--replay", "{hdm05_c3d}", "--speed", "4"], "cannot be replayed at 4x: 5 MTx at 480 Hz need"),  # > 921600 bd
])
def test_recognize_replay_refuses_bad_input_in_one_line(library, walk, capsys, args, says):
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    c3d = walk.parents[1] / "hdm05" / "c3d" / "HDM_dg_06-03_03_120.c3d"
    args = [a.format(walk=walk, mapping=mapping, hdm05_c3d=c3d) for a in args]
    assert main(["recognize", *args, "--library", str(library), "--set", "a"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
