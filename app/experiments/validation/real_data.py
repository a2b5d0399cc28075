"""Validation of virtual sensors on real data (numbers for docs/validation.md).

1. :func:`markers_vs_bones` -- one performance in both HDM05 formats (C3D
   markers and the fitted ASF/AMC skeleton): marker-based against bone-based
   virtual sensors after removing the constant rotation between the frames.
2. :func:`real_vs_virtual` -- real Xsens MTw units recorded together with
   Vicon (UNSW Neura Sparse walk), every unit with a virtual counterpart, on the
   dataset's walking window (``data-list.csv``) with held-out settings
   (:mod:`app.core.calibration`: two folds by default).
3. :mod:`app.experiments.validation.rates` -- why the rates of turn of the Vicon segments
   and the gyros disagree.
4. :mod:`app.experiments.validation.frames` -- which Vicon axis the leg units' roll
   follows (chosen on the fit halves), two units on one shank against each
   other, and the pelvis unit re-fused with its own gyro.

``python -m app.experiments.validation.real_data [DATA]`` prints all of it as Markdown.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from app.core.calibration import RealVsVirtual, align_recordings
from app.core.comparison import SensorComparison, compare_tracks, markdown_table
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of
from app.io.placements import read_placements
from app.io.xsens.trial import load_device_mapping, read_xsens_trial
from app.paths import resource

WALK = ("xsens", "neura_sparse_walk")
VICON = "S02-Trial-Walk-1-vicon.c3d"


def markers_vs_bones(c3d_path: str | Path, amc_path: str | Path) -> list[SensorComparison]:
    """Marker-based vs bone-based virtual sensors of the same performance (mounting fitted and
    scored on all 202 frames: the two are exact functions of one take, nothing is predicted)."""
    from_markers = sensors_of(load_motion(c3d_path))
    from_bones = sensors_of(load_motion(amc_path))
    if from_markers.n_frames != from_bones.n_frames:
        raise ValueError(f"{c3d_path} has {from_markers.n_frames} frames but {amc_path} {from_bones.n_frames}")
    return [compare_tracks(from_markers.sensor(n), from_bones.sensor(n)) for n in from_markers.names]


def walking_window(folder: str | Path) -> slice:
    """The dataset's walking window from ``data-list.csv`` (1-based inclusive frames) as 0-based frames."""
    path = Path(folder) / "data-list.csv"
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            row = next(csv.DictReader(handle))
        return slice(int(row["startFrame"]) - 1, int(row["endFrame"]))
    except (OSError, StopIteration, KeyError, ValueError) as exc:
        raise MotionFileError(path, f"no walking window (subj,act,startFrame,endFrame) in it ({exc})") from None


def neura_pair(imu_folder: str | Path, vicon_c3d: str | Path, *, placements: str | Path | None = None,
               mapping: str | Path | None = None):
    """(real units named by body place, virtual sensors of the Vicon take)."""
    device_map = load_device_mapping(mapping or resource("devices", "neura_sparse.toml"))
    motion = load_motion(vicon_c3d)
    virtual = sensors_of(motion, read_placements(placements) if placements else None)
    return read_xsens_trial(imu_folder, device_map), virtual


def real_vs_virtual(imu_folder: str | Path, vicon_c3d: str | Path, *, placements: str | Path | None = None,
                    mapping: str | Path | None = None, score: slice | None = None, fit: slice | None = None,
                    with_rates: bool | str = False) -> RealVsVirtual:
    """Real Xsens units against virtual sensors from synchronously recorded Vicon data.

    ``score`` defaults to the walking window of ``data-list.csv`` beside the
    IMU files; without ``fit`` the settings come from two folds of it.
    """
    real, virtual = neura_pair(imu_folder, vicon_c3d, placements=placements, mapping=mapping)
    if score is None:
        score = walking_window(imu_folder)
    return align_recordings(real, virtual, score=score, fit=fit, with_rates=with_rates)


def _section(title: str, result: RealVsVirtual) -> list[str]:
    offsets = ", ".join(f"{f.offset_s * 1000:.1f} ms" for f in result.folds)
    return ["", title, "", f"Protocol: {result.protocol}. Time offsets found (rate of turn): {offsets}.", "",
            *markdown_table(result.sensors)]


def report(data: Path) -> str:
    """Every validation on the real data folder, as Markdown."""
    from app.experiments.validation.rates import lean_model, lean_table, rate_table, rates_of_turn
    hdm = data / "hdm05"
    lines = ["### 1. HDM_dg_06-03_03_120: marker-based vs bone-based virtual sensors (in-sample, 202 frames)", ""]
    lines += markdown_table(markers_vs_bones(hdm / "c3d" / "HDM_dg_06-03_03_120.c3d",
                                             hdm / "amc" / "HDM_dg_06-03_03_120.amc"))
    walk = data.joinpath(*WALK)
    window = walking_window(walk)
    lines += _section("### 2. Neura Sparse walk, walking window: real MTw vs virtual sensors (mounting on ĝ)",
                      real_vs_virtual(walk, walk / VICON, score=window))
    lines += _section("### 3a. The same with the mounting fitted on ĝ and the rates of turn together",
                      real_vs_virtual(walk, walk / VICON, score=window, with_rates=True))
    lines += _section("### 3b. ... on ĝ and the rates of turn where they agree (across the vertical, inliers)",
                      real_vs_virtual(walk, walk / VICON, score=window, with_rates="agreeing"))
    whole = real_vs_virtual(walk, walk / VICON, score=slice(None))
    lines += _section("### 4. The whole 25 s take (36 % movement), two folds", whole)
    lines += ["", "### 5. Rates of turn: Vicon segments vs gyros on the walking window", ""]
    pair = neura_pair(walk, walk / VICON)
    lines += rate_table(rates_of_turn(*pair, window))
    lines += ["", "### 6. Held-out Δθ/Δφ less what follows sustained horizontal acceleration", ""]
    lines += lean_table(lean_model(*pair, window))
    lines += _frames_sections(walk, pair, window)
    return "\n".join(lines)


def _frames_sections(walk: Path, pair, window: slice) -> list[str]:
    from app.experiments.validation.frames import (axis_table, floor_table, refused_errors, refused_table,
                                       roll_axis_candidates, same_shank_floor)
    placements = read_placements(resource("placements", "vicon_segments.toml"))
    rows = roll_axis_candidates(pair[0], load_motion(walk / VICON), placements, window)
    return ["", "### 7. Which Vicon y axis the leg units' roll follows (bold: chosen on the fit halves)", "",
            *axis_table(rows),
            "", "### 8. Two real units on one shank against each other (held out)", "",
            *floor_table(same_shank_floor(pair[0], window)),
            "", "### 9. The pelvis unit with its orientation re-fused from its own gyro (held out)", "",
            *refused_table(refused_errors(*pair, window))]


if __name__ == "__main__":
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "shared" / "data"
    print(report(root))
