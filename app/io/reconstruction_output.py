"""What ``xmodal reconstruct`` writes, and how the window finds the recording a result came from.

:func:`write_reconstruction` writes, each file atomically (unique temporary
name, fsync, rename: :mod:`app.io.atomic`; ezc3d's writer the same way in
:func:`app.io.c3d.file.write_c3d`):

* ``OUT.asf`` + ``OUT.amc`` -- the motion on its skeleton (xmodal, HDM05/CMU tools);
* ``OUT.bvh`` -- the same motion for Blender / MotionBuilder;
* ``OUT.c3d`` -- the **virtual markers**: the knowledge bases are built from
  skeleton motions (ASF/AMC), which carry no markers, so the points are the
  reconstructed body's joint centres, one point per bone at its distal end,
  named by the bone (``lfemur`` is the left knee, ``ltibia`` the left ankle,
  ``root`` the root); millimetres, Z up, the reconstruction's rate;
* ``OUT.reconstruction.json`` -- where it came from (:class:`ResultSource`):
  the recording, its device mapping and skeleton, the library and the rate, so
  opening the result in the window draws the measured units over it.

:func:`result_source` finds that record for an opened AMC, BVH, ASF, C3D or
the folder of one result.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from app.core.dof_motion import DofMotion
from app.core.motion import MarkerMotion, Provenance
from app.io.atomic import write_text_atomic
from app.io.errors import MotionFileError

SOURCE_SUFFIX = ".reconstruction.json"
FORMAT = 1


@dataclass(frozen=True)
class ResultSource:
    """The inputs of one reconstruction: absolute paths (or None) and the rate in Hz; ``motion`` is the AMC."""

    recording: str
    library: str
    rate: float
    motion: str
    mapping: str | None = None
    recording_skeleton: str | None = None


def joint_centres(motion: DofMotion, source: str = "reconstruction") -> MarkerMotion:
    """The motion's joint centres as named points: (T, B, 3) metres, one per bone (its distal end)."""
    joints, _ = motion.forward()
    return MarkerMotion(positions=joints, labels=motion.skeleton.names, rate=motion.rate,
                        provenance=Provenance(source=source, format="c3d", subject="xmodal"), units="m")


def write_reconstruction(out: Path, motion: DofMotion, source: ResultSource | None = None) -> list[Path]:
    """Write ``out`` + ``.asf``/``.amc``/``.bvh``/``.c3d`` (and the source record); returns the paths written."""
    from app.io.acclaim.amc_writer import write_amc
    from app.io.acclaim.asf_writer import write_asf
    from app.io.bvh.writer import write_bvh
    from app.io.c3d.file import write_c3d

    out = Path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):  # a file where a folder of the path should be
        raise MotionFileError(out.parent, "cannot be made a folder for the output: a file is in the way "
                                          "(give --out a path inside a folder)") from None
    asf = write_asf(out.with_suffix(".asf"), motion.skeleton, name=out.name)
    written = [asf, write_amc(out.with_suffix(".amc"), motion, asf_name=asf.name),
               write_bvh(out.with_suffix(".bvh"), motion),
               write_c3d(joint_centres(motion, str(out)), out.with_suffix(".c3d"))]
    if source is not None:
        record = {"format": FORMAT, **asdict(source)}
        written.append(write_text_atomic(out.with_name(out.name + SOURCE_SUFFIX), json.dumps(record, indent=2)))
    return written


def _record_of(path: Path) -> Path | None:
    if path.is_dir():
        found = sorted(path.glob(f"*{SOURCE_SUFFIX}"))
        return found[0] if len(found) == 1 else None
    if path.name.endswith(SOURCE_SUFFIX):
        return path
    candidate = path.with_name(path.with_suffix("").name + SOURCE_SUFFIX)
    return candidate if candidate.is_file() else None


def result_source(path: str | Path) -> ResultSource | None:
    """The :class:`ResultSource` of a reconstruction output (a file of it, or its folder), else None.

    A damaged or foreign record counts as none: the file then opens as any other.
    """
    record = _record_of(Path(path))
    if record is None:
        return None
    try:
        data = json.loads(record.read_text(encoding="utf-8"))
        if data.pop("format", None) != FORMAT:
            return None
        source = ResultSource(**data)
    except (OSError, ValueError, TypeError):
        return None
    return source if np.isfinite(source.rate) and Path(source.motion).is_file() else None
