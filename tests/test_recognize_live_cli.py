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
    assert "a class is named when its cost per frame is under its threshold" in captured.err
    lines = [line.split() for line in captured.out.splitlines()]
    times = [float(x[0]) for x in lines]
    assert len(lines) >= 6 and times == [0.5 * (k + 1) for k in range(len(lines))]  # every step, none skipped
    costs = [float(line.split("| cost per frame: ")[1].split()[1]) for line in captured.out.splitlines()]
    assert all(c >= 0 for c in costs)
    named = [x[2] for x in lines]  # "nothing" (known) or the class named
    assert named.count("jumping_jack") > len(named) / 2, named
    assert all(x[3] == "(cost" and "< threshold" in " ".join(x) for x in lines if x[2] == "jumping_jack")


def test_recognize_says_nothing_known_while_the_demo_device_stands_still_or_kicks(library, capsys):
    """The library holds squat, jumping_jack and rotate_arms: a kick is none of them."""
    assert main(["recognize", "--port", "xmodalsim://demo?motion=kick", "--library", str(library),
                 "--set", "a", "--duration", "4"]) == 0
    lines = capsys.readouterr().out.splitlines()
    nothing = [line for line in lines if "nothing known (best: " in line and " > threshold " in line]
    assert len(lines) >= 6 and len(nothing) >= 0.8 * len(lines), lines


def test_recognize_without_rejection_names_the_top_class_every_step(library, capsys):
    assert main(["recognize", "--port", "xmodalsim://demo?motion=kick", "--library", str(library),
                 "--set", "a", "--duration", "2", "--no-reject"]) == 0
    captured = capsys.readouterr()
    assert "the top class is named at every step" in captured.err
    assert captured.out and "nothing known" not in captured.out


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


def test_recognize_a_real_trial_file_ranks_on_its_three_units_levelled_causally(library, walk, capsys):
    """A FILE (no device): the walk's hip and shanks levelled on a running gravity estimate, fed as a stream."""
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    assert main(["recognize", str(walk), "--mapping", str(mapping), "--level", "--library", str(library),
                 "--set", "ghat"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "causally" in out[0] and "hip, left_lower_leg, right_lower_leg; levelled on a running estimate" in out[0]
    assert [float(line.split()[0]) for line in out[1:]] == [0.5 * (k + 1) for k in range(len(out) - 1)]
    assert len(out) - 1 >= 49  # 25 s (the causal filter's delay may leave the last frame out)


def test_recognize_a_file_levelled_on_the_whole_take_is_labelled_offline(library, walk, capsys):
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    assert main(["recognize", str(walk), "--mapping", str(mapping), "--level", "whole-take", "--library",
                 str(library), "--set", "ghat"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("OFFLINE (levelled on the whole take's mean gravity")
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
    (["--replay", "{hdm05_c3d}", "--speed", "4"],  # 5 units at 480 Hz > 921600 bd: the speed that fits
     "cannot be replayed at 4x: 5 units at 480 Hz need 1420 kbit/s, more than the simulated 921600 bd link "
     "carries; --speed 2.34 fits"),
])
def test_recognize_replay_refuses_bad_input_in_one_line(library, walk, capsys, args, says):
    mapping = Path(__file__).resolve().parents[1] / "resources" / "devices" / "neura_sparse.toml"
    c3d = walk.parents[1] / "hdm05" / "c3d" / "HDM_dg_06-03_03_120.c3d"
    args = [a.format(walk=walk, mapping=mapping, hdm05_c3d=c3d) for a in args]
    assert main(["recognize", *args, "--library", str(library), "--set", "a"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
