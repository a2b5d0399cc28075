"""Opening what ``xmodal reconstruct`` wrote: the reconstructed body with the recording's units drawn over it
(the measured curves beside the body's virtual-sensor curves, the measured units' frames on the body)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


HELD_OUT = "cut_amc/squat1Reps/HDM_tr_squat1Reps_041_120.amc"


def make_result(shared_data: Path, root: Path) -> Path:
    """``xmodal reconstruct`` of actor tr's squat from a library of actors bd and bk's squats (links); the
    result's stem.  Shared with docs/make_reconstruction_result_screenshot.py."""
    from app.main import main

    library = root / "library"
    (library / "asf").mkdir(parents=True)
    for actor in ("bd", "bk", "tr"):
        (library / "asf" / f"HDM_{actor}.asf").symlink_to(shared_data / "hdm05" / "asf" / f"HDM_{actor}.asf")
    (library / "squat1Reps").mkdir()
    for amc in sorted((shared_data / "hdm05" / "cut_amc" / "squat1Reps").glob("*.amc")):
        if amc.name.split("_")[1] in ("bd", "bk"):
            (library / "squat1Reps" / amc.name).symlink_to(amc)
    out = root / "result" / "squat"
    assert main(["reconstruct", str(shared_data / "hdm05" / HELD_OUT), "--library", str(library), "--out", str(out),
                 "--skeleton", str(shared_data / "hdm05" / "asf" / "HDM_tr.asf")]) == 0
    return out


@pytest.fixture(scope="module")
def result(shared_data, tmp_path_factory) -> Path:
    return make_result(shared_data, tmp_path_factory.mktemp("reconstruction"))


@pytest.mark.parametrize("opened", ["folder", ".bvh"])
def test_a_reconstruction_opens_with_its_recordings_units_over_it(window, wait_opened, result, opened, qtbot):
    window.files.open(result.parent if opened == "folder" else result.with_suffix(opened))
    wait_opened(window, overlay=True)
    session = window.session
    assert session.document.path == result.with_suffix(".amc")  # the BVH and the folder open the AMC
    assert session.offset == 0.0  # frame for frame with its input
    doc, overlay = session.document, session.overlay
    hip = overlay.signals["hip"]  # the measured curves the plots draw dashed over the body's own
    assert np.isfinite(hip.theta).mean() > 0.99 and len(hip.theta) == doc.sensors.n_frames
    units = window.measured_units
    qtbot.waitUntil(lambda: units.layer is not None and units.layer.attached)
    assert units.layer.names == doc.sensor_names
    session.set_frame(10)
    first = np.array(units.layer.mesh.points).reshape(-1, 4, 3)
    np.testing.assert_allclose(first[:, 0], doc.triads[10, :, 0], atol=1e-9)  # at the body's sensor places
    session.set_frame(doc.sensors.n_frames // 2)  # the bottom of the squat: the units have moved
    assert np.abs(np.array(units.layer.mesh.points).reshape(-1, 4, 3)[:, 0] - first[:, 0]).max() > 0.1
    # the measured hip unit and the reconstructed body's hip unit point the same way (its heading is the hip's)
    measured = units.triads[:, 0, 1] - units.triads[:, 0, 0]
    virtual = doc.triads[:, 0, 1] - doc.triads[:, 0, 0]
    cosine = (measured * virtual).sum(axis=1) / np.linalg.norm(measured, axis=1) / np.linalg.norm(virtual, axis=1)
    assert np.degrees(np.arccos(np.clip(np.median(cosine), -1, 1))) < 30.0


def test_a_result_whose_recording_is_gone_opens_the_body_and_says_so(window, wait_opened, result, tmp_path, qtbot):
    import json
    import shutil

    moved = tmp_path / "moved"
    shutil.copytree(result.parent, moved)
    record = moved / "squat.reconstruction.json"
    data = json.loads(record.read_text())
    data.update(recording=str(tmp_path / "gone.amc"), motion=str(moved / "squat.amc"))
    record.write_text(json.dumps(data))
    errors = []
    window.files.error.connect(errors.append)
    window.files.open(moved / "squat.bvh")
    wait_opened(window)
    qtbot.waitUntil(lambda: bool(errors), timeout=10_000)
    assert window.session.document.path == moved / "squat.amc" and window.session.overlay is None
    assert len(errors) == 1 and errors[0].count("gone.amc") == 1 and "recording of this reconstruction" in errors[0]
    assert window.measured_units.layer is None
