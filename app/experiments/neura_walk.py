"""The real Neura Sparse walk (Xsens MTw with Vicon) for the retrieval benchmark.

* :func:`walk_residuals` -- the real units' residuals against virtual sensors
  from the synchronous Vicon recording, measured with the project's own
  alignment (:func:`app.core.retrieval.sensor_errors.measured_residuals`); the
  query simulation replays them.
* :func:`walk_query` -- the real units as a retrieval query with the sensors the
  walk has (pelvis and both shanks), in the HDM05 sensor conventions
  (:func:`app.core.retrieval.calibration.to_library_frames`).
"""

from __future__ import annotations

from pathlib import Path

from app.core.retrieval.sensor_errors import measured_residuals
from app.io.errors import MotionFileError
from app.io.loader import load_motion, sensors_of
from app.io.placements import read_placements
from app.io.xsens.trial import load_device_mapping, read_xsens_trial
from app.paths import resource

VICON_FILE = "S02-Trial-Walk-1-vicon.c3d"
WALK_SENSORS = ("hip", "left_lower_leg", "right_lower_leg")


def walk_folder(data: str | Path) -> Path:
    """``data/xsens/neura_sparse_walk`` (or ``data`` itself) if it holds the walk."""
    data = Path(data)
    for candidate in (data / "xsens" / "neura_sparse_walk", data / "neura_sparse_walk", data):
        if (candidate / VICON_FILE).is_file():
            return candidate
    raise MotionFileError(data, f"holds no Neura Sparse walk (expected xsens/neura_sparse_walk/{VICON_FILE})")


def real_units(folder: str | Path):
    """The walk's MTw units named by body place (``resources/devices/neura_sparse.toml``)."""
    return read_xsens_trial(folder, load_device_mapping(resource("devices", "neura_sparse.toml")))


def walk_residuals(folder: str | Path) -> tuple:
    """``((sensor, Residual), ...)`` for pelvis and both shanks of the walk."""
    folder = Path(folder)
    virtual = sensors_of(load_motion(folder / VICON_FILE), read_placements(resource("placements",
                                                                                    "vicon_segments.toml")))
    try:
        residuals = measured_residuals(real_units(folder).select(WALK_SENSORS), virtual)
    except ValueError as exc:
        raise MotionFileError(folder, str(exc)) from None
    return tuple(residuals.items())


def walk_query(folder: str | Path):
    """The walk's pelvis and shank units, levelled into the HDM05 sensor frames.

    Returns
    -------
    features : BaseFeatures
        Raw v_a, v_â, v_ĝ of the three units (columns of :data:`WALK_SENSORS`), at 100 Hz.
    rotations_deg : dict of str to float
        How far each unit was turned (:func:`app.core.retrieval.calibration.level_to_library`).
    """
    from app.core.features.pipeline import feature_matrix, fill_gaps
    from app.core.features.sets import FEATURE_SETS
    from app.core.retrieval.calibration import level_to_library
    from app.core.retrieval.settings import BaseFeatures

    recording, angles = level_to_library(real_units(folder).select(WALK_SENSORS))
    sets = {fs: fill_gaps(feature_matrix(recording, fs, order=WALK_SENSORS))[0] for fs in FEATURE_SETS}
    return BaseFeatures(float(recording.rate), sets, WALK_SENSORS), angles
