"""Acclaim AMC motions (HDM05, CMU) into :class:`app.core.skeleton.SkeletonMotion`.

An AMC file stores, per frame, the dof values of every bone of an ASF
skeleton (:mod:`app.io.acclaim.asf`).  The root line holds the values named by the
ASF's ``:root order`` (normally ``TX TY TZ RX RY RZ``): a translation in ASF
length units and the root's dof angles.  Everything else is converted to the
project's conventions and run through forward kinematics
(:func:`app.core.kinematics.forward_kinematics`):

* root position (metres, Z up) = ``A (t * 0.0254 / u)`` plus the ASF's root
  ``position``, with ``A`` the Y-up to Z-up rotation
  :data:`app.io.acclaim.asf.ASF_TO_ZUP` and ``u`` the ASF ``:units length``;
* angles are degrees when the file says ``:DEGREES`` or, failing that, when
  the ASF's ``angle`` unit is ``deg``; ``:RADIANS`` means radians.

The frame rate is not in the format: HDM05 names end with it (``..._120.amc``),
CMU files are 120 Hz; xmodal's writer states it in a ``# frame rate: 100 Hz``
comment (:func:`stated_rate`); pass ``rate=`` for anything else.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np

from app.core.kinematics import dof_rotations, forward_kinematics
from app.core.motion import Provenance
from app.core.skeleton import Skeleton, SkeletonMotion
from app.io.acclaim.amc_values import parse_amc
from app.io.acclaim.text import read_latin1
from app.io.acclaim.asf import ASF_TO_ZUP, read_asf
from app.io.errors import MotionFileError

DEFAULT_RATE = 120.0
_HDM05_NAME = re.compile(r"^(HDM_[A-Za-z]+)_.*_(\d+)$")
_RATE_COMMENT = re.compile(r"^# frame rate: ([0-9]+(?:\.[0-9]*)?) Hz\s*$", re.M)


def guess_rate(path: str | Path) -> float:
    """Frames per second implied by the file name: the trailing ``_120`` of
    HDM05 names, else the CMU default of 120 Hz."""
    match = _HDM05_NAME.match(Path(path).stem)
    return float(match.group(2)) if match else DEFAULT_RATE


def stated_rate(text: str) -> float | None:
    """The rate of a ``# frame rate: 100 Hz`` header comment (xmodal's AMC writer), else None."""
    match = _RATE_COMMENT.search(text[:4096])
    return float(match.group(1)) if match and float(match.group(1)) > 0 else None


def read_amc(path: str | Path, skeleton: Skeleton, rate: float | None = None) -> SkeletonMotion:
    """Read an AMC motion of ``skeleton``.

    Parameters
    ----------
    path : str or Path
    skeleton : Skeleton
        From :func:`app.io.acclaim.asf.read_asf` (its provenance details carry the
        length and angle units and the root order).
    rate : float, optional
        Frames per second; default from :func:`guess_rate`.

    Returns
    -------
    SkeletonMotion
        (T, B, 3) joint positions in metres, Z up, and (T, B, 4) bone
        orientations; ``provenance.details`` has ``first_frame`` and ``skeleton``.

    Raises
    ------
    MotionFileError
        Missing or broken file, unknown bone, wrong number of values or a
        non-number (the message names the line).
    """
    path = Path(path)
    text = read_latin1(path, "AMC motion")
    amc = parse_amc(path, text, skeleton)
    details = skeleton.provenance.details
    degrees = (":DEGREES" in amc.flags or (":RADIANS" not in amc.flags
                                           and details.get("angle_unit", "deg") == "deg"))
    to_rad = np.pi / 180 if degrees else 1.0
    root_positions, root_rotations = _root_motion(amc.values[0], skeleton.dofs[0], to_rad, details)
    angles = [None] + [v * to_rad if v.shape[1] else None for v in amc.values[1:]]
    positions, orientations = forward_kinematics(skeleton, root_positions, root_rotations, angles)
    if not np.isfinite(positions).all():
        raise MotionFileError(path, "AMC values give non-finite joint positions (nan or inf in the file)")
    subject = skeleton.provenance.subject
    provenance = Provenance(source=str(path), format="amc", subject=subject,
                            details={"first_frame": amc.first_frame, "skeleton": skeleton.provenance.source,
                                     "flags": amc.flags})
    return SkeletonMotion(skeleton=skeleton, joint_positions=positions, bone_orientations=orientations,
                          rate=(stated_rate(text) or guess_rate(path)) if rate is None else rate,
                          provenance=provenance)


def _root_motion(values: np.ndarray, dofs, to_rad: float, details) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) root positions in metres (Z up) and (T, 4) root dof rotations."""
    translation = np.zeros((values.shape[0], 3))
    for column, dof in enumerate(dofs):
        if dof in ("tx", "ty", "tz"):
            translation[:, "xyz".index(dof[1])] = values[:, column]
    scale = details.get("metres_per_unit", 1.0)
    offset = np.asarray(details.get("root_position_m", (0.0, 0.0, 0.0)))
    positions = ASF_TO_ZUP.apply(translation * scale) + offset
    rot_columns = [c for c, d in enumerate(dofs) if d.startswith("r")]
    rotations = dof_rotations(dofs, values[:, rot_columns] * to_rad)
    return positions, rotations.as_quat(scalar_first=True)


def skeleton_candidates(amc_path: str | Path) -> list[Path]:
    """Where :func:`find_skeleton` looks, in order of preference."""
    amc_path = Path(amc_path)
    stem = amc_path.stem
    names = [stem]
    hdm = _HDM05_NAME.match(stem)
    if hdm:
        names.append(hdm.group(1))          # HDM_bd_squat1Reps_001_120 -> HDM_bd
    elif "_" in stem:
        names.append(stem.split("_", 1)[0])  # CMU 35_01 -> 35
    folders = [amc_path.parent] + [parent / "asf" for parent in amc_path.resolve().parents]
    out = []
    for folder in folders:
        for name in names:
            out.extend([folder / f"{name}.asf", folder / f"{name}.ASF"])
    return list(dict.fromkeys(out))


def find_skeleton(amc_path: str | Path) -> Path:
    """The ASF of an AMC file: beside it (same stem, or the HDM05/CMU name
    ``HDM_bd_...amc -> HDM_bd.asf``, ``35_01.amc -> 35.asf``) or in an ``asf/``
    folder of any parent folder.

    Raises
    ------
    MotionFileError
        No skeleton found; the message lists where it looked.
    """
    candidates = skeleton_candidates(amc_path)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    looked = list(dict.fromkeys(str(c.parent / c.stem) + ".asf" for c in candidates))
    raise MotionFileError(amc_path, "no ASF skeleton found for this motion; looked for "
                                    + ", ".join(looked) + ". Choose the skeleton file yourself.")


def load_amc(path: str | Path, skeleton_path: str | Path | None = None,
             rate: float | None = None) -> SkeletonMotion:
    """Read an AMC with its skeleton (found by :func:`find_skeleton` unless given)."""
    skeleton_path = Path(find_skeleton(path) if skeleton_path is None else skeleton_path)
    return read_amc(path, _cached_skeleton(skeleton_path), rate=rate)


def _cached_skeleton(path: Path) -> Skeleton:
    """read_asf, reused while the file is unchanged: a database of cut motions
    shares a handful of skeletons, and Skeleton objects are immutable."""
    try:
        stat = path.stat()
    except OSError:
        return read_asf(path)  # let the reader report the problem
    return _read_asf_cached(str(path.resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=32)
def _read_asf_cached(path: str, mtime_ns: int, size: int) -> Skeleton:
    del mtime_ns, size  # part of the cache key only
    return read_asf(path)
