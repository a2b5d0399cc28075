"""xmodal query --excerpts: where in a library's (long) documents a motion happens, with times."""

from pathlib import Path

import pytest

from app.core.demo import generate_clip, generate_demo
from app.io.c3d.file import write_c3d
from app.main import main


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("excerpts") / "takes"
    (root / "demo").mkdir(parents=True)
    (root / "squat").mkdir()
    write_c3d(generate_demo(3).markers, root / "demo" / "long_take.c3d")  # every class once, ~45 s
    write_c3d(generate_clip("squat", seed=1, duration=4.0).markers, root / "squat" / "squat_1.c3d")
    lib = root.parent / "lib"
    assert main(["index", str(root), "--out", str(lib), "--quiet"]) == 0
    return root, lib


def test_excerpts_are_listed_with_times_and_the_copy_first(library, capsys):
    root, lib = library
    query = root / "squat" / "squat_1.c3d"
    assert main(["query", str(query), "--library", str(lib), "--set", "a", "-k", "3", "--excerpts"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 6]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    assert float(rows[0][1]) == 0.0 and rows[0][5] == str(query.resolve()) and float(rows[0][2]) == 0.0
    costs = [float(r[1]) for r in rows]
    assert costs == sorted(costs)
    for r in rows:
        assert 0.0 <= float(r[2]) < float(r[3])
    assert any(r[5].endswith("long_take.c3d") for r in rows[1:])  # found inside the long take
    assert "% of the" in out and "DTW cells computed" in out


def test_excerpts_refuse_a_bad_k_in_one_line(library, capsys):
    root, lib = library
    assert main(["query", str(root / "squat" / "squat_1.c3d"), "--library", str(lib), "--set", "a", "-k", "0",
                 "--excerpts"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_recognize_prints_the_running_ranking(library, capsys):
    root, lib = library
    clip = root / "squat" / "squat_1.c3d"
    assert main(["recognize", str(clip), "--library", str(lib), "--set", "a", "--window", "5"]) == 0
    lines = [line.split() for line in capsys.readouterr().out.splitlines()[1:]]
    times = [float(x[0]) for x in lines]
    assert times[:8] == [0.5 * (k + 1) for k in range(8)] and len(lines) <= 9  # 4 s (+ a last frame) by 0.5 s
    # the stream is fed causally and a class is named only under its threshold and when it matches better
    # than standing still (the clip starts and ends standing): its own template ranks first at every update,
    # is named while the squat is performed
    ranked = [x[x.index("frame:") + 1:] for x in lines]
    assert all(r[0] == "squat" and float(r[1]) < float(r[3]) for r in ranked)
    assert any(x[2] == "squat" and x[3] == "(cost" for x in lines)


def test_a_query_longer_than_twice_every_document_says_why_nothing_is_found(library, capsys, tmp_path):
    root, lib = library
    long_query = tmp_path / "long_query.c3d"
    write_c3d(generate_demo(5).markers, long_query)  # ~45 s: a match would need >= 22 s; the library's clip has 4
    small = tmp_path / "small"
    (small / "squat").mkdir(parents=True)
    write_c3d(generate_clip("squat", seed=1, duration=4.0).markers, small / "squat" / "squat_1.c3d")
    assert main(["index", str(small), "--out", str(tmp_path / "lib"), "--quiet"]) == 0
    assert main(["query", str(long_query), "--library", str(tmp_path / "lib"), "--set", "a", "--excerpts"]) == 0
    out = capsys.readouterr().out
    assert "no excerpt: a query of" in out and "the longest document has 121" in out  # 4 s at 30 Hz, both ends


def test_the_excerpt_rule_is_chosen_and_printed(library, capsys):
    root, lib = library
    query = root / "squat" / "squat_1.c3d"
    base = ["query", str(query), "--library", str(lib), "--set", "a", "-k", "3", "--excerpts"]
    assert main(base) == 0
    assert "per-frame cost, tempo 1/3x to 3x" in capsys.readouterr().out  # the default
    assert main(base + ["--excerpt-tempo", "2", "--excerpt-cost", "accumulated"]) == 0
    out = capsys.readouterr().out
    assert "accumulated cost, tempo 1/2x to 2x" in out and "hits closer than 60 frames are one" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 6]
    assert float(rows[0][1]) == 0.0 and rows[0][5] == str(query.resolve())
