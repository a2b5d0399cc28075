"""xmodal index / query / evaluate on a small library of demo clips (and a subset of HDM05)."""

import csv
from pathlib import Path

import numpy as np
import pytest

from app.core.demo import generate_clip
from app.core.retrieval.chance import chance_max_f
from app.io.c3d.file import write_c3d
from app.main import main

CLASSES = ("squat", "jumping_jack", "rotate_arms")


@pytest.fixture(scope="module")
def clips(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cli") / "clips"
    for motion_class in CLASSES:
        (root / motion_class).mkdir(parents=True)
        for seed in range(3):
            write_c3d(generate_clip(motion_class, seed=seed, duration=4.0).markers,
                      root / motion_class / f"{motion_class}_{seed}.c3d")
    return root


@pytest.fixture(scope="module")
def library(clips) -> Path:
    lib = clips.parent / "lib"
    assert main(["index", str(clips), "--out", str(lib), "--quiet"]) == 0
    return lib


def test_index_prints_progress_and_reports_broken_files(clips, tmp_path, capsys):
    broken = tmp_path / "in" / "squat"
    broken.mkdir(parents=True)
    (broken / "bad.c3d").write_bytes(b"\0" * 10)
    (broken / "good.c3d").write_bytes((clips / "squat" / "squat_0.c3d").read_bytes())
    assert main(["index", str(tmp_path / "in"), "--out", str(tmp_path / "lib")]) == 0
    captured = capsys.readouterr()
    assert "[1/2] failed: " in captured.err and "bad.c3d" in captured.err
    assert "[2/2] indexed: " in captured.err
    assert "1 added, 0 updated, 0 unchanged, 0 removed, 1 failed" in captured.out


def _rows(text: str):
    return [line.split() for line in text.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 5]


def test_query_prints_the_ranked_documents(clips, library, capsys):
    query = clips / "jumping_jack" / "jumping_jack_1.c3d"
    assert main(["query", str(query), "--library", str(library), "--set", "ghat", "-k", "4"]) == 0
    out = capsys.readouterr().out
    rows = _rows(out)
    assert [r[0] for r in rows] == ["1", "2", "3", "4"]
    assert rows[0][3] == "-" and rows[0][4] == str(query.resolve())  # itself first, no actor
    assert float(rows[0][1]) == 0.0
    assert [r[2] for r in rows[:3]] == ["jumping_jack"] * 3
    distances = [float(r[1]) for r in rows]
    assert distances == sorted(distances)
    assert "full DTW of 9 documents" in out


def test_query_normalization_is_a_parameter(clips, library, capsys):
    query = clips / "squat" / "squat_2.c3d"
    results = {}
    for normalization in ("none", "n_plus_m"):
        assert main(["query", str(query), "--library", str(library), "--set", "a", "-k", "9",
                     "--normalization", normalization]) == 0
        results[normalization] = {r[4]: float(r[1]) for r in _rows(capsys.readouterr().out)}
    from app.io.library import MotionLibrary
    frames = {d.path: d.frames for d in MotionLibrary(library).documents}
    own = frames[str(query.resolve())]
    for path, cost in results["none"].items():
        assert results["n_plus_m"][path] == pytest.approx(cost / (own + frames[path]), rel=1e-4)  # 6 printed digits


def test_query_with_feedback_adds_the_nearest_documents_distances(clips, library, capsys):
    """d'(q, x) = d(q, x) + w * d(y, x), y the query's nearest document (m = 1): from the printed distances."""
    query = clips / "rotate_arms" / "rotate_arms_0.c3d"
    common = ["--library", str(library), "--set", "ghat", "-k", "9", "--normalization", "n_plus_m"]
    assert main(["query", str(query), *common]) == 0
    plain = {r[4]: float(r[1]) for r in _rows(capsys.readouterr().out)}
    nearest = min(plain, key=plain.get)
    assert main(["query", nearest, *common]) == 0
    from_nearest = {r[4]: float(r[1]) for r in _rows(capsys.readouterr().out)}
    assert main(["query", str(query), *common, "--feedback", "1", "--feedback-weight", "2"]) == 0
    out = capsys.readouterr().out
    assert "feedback from the 1 nearest x 2" in out and "18 full DTW of 9 documents" in out
    fed = {r[4]: float(r[1]) for r in _rows(out)}
    for path, value in fed.items():
        assert value == pytest.approx(plain[path] + 2 * from_nearest[path], rel=1e-4, abs=1e-5)
    assert list(fed) == sorted(fed, key=fed.get)
    assert main(["query", str(query), *common, "--feedback", "1", "--excerpts"]) == 2
    assert "leave it out with --excerpts" in capsys.readouterr().err


def test_query_errors_name_the_file(library, tmp_path, capsys):
    missing = tmp_path / "nope.c3d"
    assert main(["query", str(missing), "--library", str(library), "--set", "a"]) == 2
    assert "nope.c3d" in capsys.readouterr().err
    assert main(["query", str(missing), "--library", str(tmp_path), "--set", "a"]) == 2
    assert "not a motion library" in capsys.readouterr().err


def test_evaluate_writes_tables_markdown_and_figure(clips, library, tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["evaluate", "--queries", str(clips), "--library", str(library), "--out", str(out),
                 "--top", "3"]) == 0
    for name in ("evaluation.md", "fig4.png", "max_f.csv", "confusion_ghat.csv", "true_matches_a.csv",
                 "queries_ahat.csv"):
        assert (out / name).stat().st_size > 0
    assert (out / "fig4.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(out / "confusion_ghat.csv", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][1:] == sorted(CLASSES)
    # each query finds itself at distance 0, so every row's own class has at least 1/3 of the top 3
    for row in rows[1:]:
        shares = dict(zip(rows[0][1:], map(float, row[1:])))
        assert sum(shares.values()) == pytest.approx(1.0) and shares[row[0]] >= 1 / 3
    with open(out / "true_matches_a.csv", encoding="utf-8") as handle:
        counts = [int(r[1]) for r in list(csv.reader(handle))[1:]]
    assert len(counts) == 4 and sum(counts) == 9 and counts[0] == 0
    text = (out / "evaluation.md").read_text(encoding="utf-8")
    assert "| average |" in text and "normalization 'none'" in text
    # three classes of three documents among nine: T and the chance level beside every class
    assert f"| squat | 3 | {chance_max_f(3, 9):.2f} |" in text
    assert "paper's protocol = given v_a" in text and "Equal class sizes: every class subsampled to T = 3" in text


def test_evaluate_puts_the_papers_protocol_beside_other_settings(clips, library, tmp_path, capsys):
    out = tmp_path / "eval_norm"
    assert main(["evaluate", "--queries", str(clips), "--library", str(library), "--out", str(out),
                 "--sets", "ghat", "--normalization", "n_plus_m"]) == 0
    printed = capsys.readouterr().out
    assert "paper's protocol" in printed and "chance" in printed
    text = (out / "evaluation.md").read_text(encoding="utf-8")
    section = text[text.index("beside the paper's protocol"):]
    assert "| class | T | chance | given v_ĝ | paper's protocol v_ĝ |" in section
    average = next(line for line in section.splitlines() if line.startswith("| **average** |"))
    given, paper = (float(c.strip(" *")) for c in average.split("|")[4:6])
    assert 0 < given <= 1 and 0 < paper <= 1


@pytest.mark.data
def test_hdm05_benchmark_on_a_subset(shared_data, tmp_path, capsys):
    """Three classes, two takes per actor: the whole protocol, kept small."""
    source = shared_data / "hdm05" / "cut_amc"
    subset = tmp_path / "hdm05" / "cut_amc"
    for motion_class in ("squat1Reps", "jogLeftCircle4StepsRstart", "rotateArmsBothBackward1Reps"):
        (subset / motion_class).mkdir(parents=True)
        for actor in ("bd", "bk", "dg", "mm", "tr"):
            for path in sorted((source / motion_class).glob(f"HDM_{actor}_*.amc"))[:2]:
                (subset / motion_class / path.name).symlink_to(path)  # the ASF is found beside the real file
    out = tmp_path / "out"
    assert main(["evaluate", "--benchmark", "hdm05", "--data", str(tmp_path / "hdm05"), "--library",
                 str(tmp_path / "lib"), "--out", str(out), "--limit-per-class", "2", "--classical"]) == 0
    printed = capsys.readouterr().out
    assert "actors bd, bk, dg (18 documents)" in printed and "actors mm, tr (6 queries)" in printed
    assert "5° about a random axis and 2 cm" in printed
    with open(out / "max_f.csv", encoding="utf-8") as handle:
        rows = {r[0]: r[1:] for r in csv.reader(handle)}
    assert rows["class"] == ["T", "chance", "v_a", "v_â", "v_ĝ", "paper v_a", "paper v_â", "paper v_ĝ"]
    assert rows["rotateArmsBothBackward1Reps"][5:] == ["0.39", "0.43", "0.64"]
    # six of the 18 documents per class: a random ranking's expected max F with T = 6 of N = 18
    assert rows["rotateArmsBothBackward1Reps"][:2] == ["6", f"{chance_max_f(6, 18):.2f}"]
    values = np.array([float(v) for v in rows["average"][2:5]])
    assert np.all((values > 0) & (values <= 1))
    # three very different classes: far better than the 1/3 chance level in v_ĝ
    assert values[2] > 0.6


def test_query_and_evaluate_with_a_subset_of_sensors(clips, library, tmp_path, capsys):
    query = clips / "squat" / "squat_2.c3d"
    walk = ["hip", "left_lower_leg", "right_lower_leg"]
    assert main(["query", str(query), "--library", str(library), "--set", "ghat", "-k", "3", "--sensors", *walk]) == 0
    out = capsys.readouterr().out
    rows = _rows(out)
    assert rows[0][4] == str(query.resolve()) and float(rows[0][1]) == 0.0  # itself, on three sensors
    assert "sensors hip left_lower_leg right_lower_leg" in out and "classes among them: squat" in out
    three = [float(r[1]) for r in rows]
    assert main(["query", str(query), "--library", str(library), "--set", "ghat", "-k", "3"]) == 0
    five = [float(r[1]) for r in _rows(capsys.readouterr().out)]
    assert three[1] < five[1]  # fewer sensors, fewer terms in every local cost
    result = tmp_path / "eval3"
    assert main(["evaluate", "--queries", str(clips), "--library", str(library), "--out", str(result),
                 "--sets", "ghat", "--sensors", *walk]) == 0
    assert "sensors compared: hip, left_lower_leg, right_lower_leg" in (result / "evaluation.md").read_text("utf-8")


@pytest.mark.data
def test_hdm05_validated_protocol_on_a_subset(shared_data, tmp_path, capsys):
    """Settings chosen by leave-one-actor-out on the database actors, reported once, another split."""
    source = shared_data / "hdm05" / "cut_amc"
    subset = tmp_path / "hdm05" / "cut_amc"
    for motion_class in ("squat1Reps", "jogLeftCircle4StepsRstart", "rotateArmsBothBackward1Reps"):
        (subset / motion_class).mkdir(parents=True)
        for actor in ("bd", "bk", "dg", "mm", "tr"):
            for path in sorted((source / motion_class).glob(f"HDM_{actor}_*.amc"))[:2]:
                (subset / motion_class / path.name).symlink_to(path)
    out = tmp_path / "out"
    assert main(["evaluate", "--benchmark", "hdm05", "--data", str(tmp_path / "hdm05"), "--out", str(out),
                 "--grid", "quick", "--no-degradation", "--database-actors", "bk", "tr", "dg",
                 "--query-actors", "bd", "--walk", str(shared_data / "xsens" / "neura_sparse_walk")]) == 0
    printed = capsys.readouterr().out
    assert "validated 24 settings by leave-one-actor-out" in printed and "chosen overall: " in printed
    with open(out / "validation.csv", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    # one fold per database actor and none for the query actor
    assert rows[0][-3:] == ["held_out_bk", "held_out_dg", "held_out_tr"] and len(rows) == 25
    assert rows[0][7:9] == ["feedback_documents", "feedback_weight"]
    text = (out / "protocol.md").read_text(encoding="utf-8")
    for part in ("**chosen overall:", "classical test", "Balanced variant", "as a query", "three sensors",
                 "| class | T | chance | paper v_a | paper v_â | paper v_ĝ | validated v_a |",
                 "every class subsampled to T = 6 documents"):
        assert part in text
    assert (out / "chosen" / "fig4.png").stat().st_size > 0 and (out / "classical" / "max_f.csv").is_file()
