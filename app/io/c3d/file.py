"""Read and write optical marker recordings in the C3D format (via ezc3d).

:func:`read_c3d` returns a :class:`~app.core.motion.MarkerMotion` in metres
with subject prefixes stripped from the labels and every missing sample as
NaN; model outputs stored as points (Plug-in Gait joint angles, forces, ...;
:func:`app.io.c3d.labels.split_points`) are left out of it and named in its
provenance; :func:`write_c3d` writes one back so that reading it reproduces the
motion to float32 precision.  :func:`read_c3d_header` answers "what is in
this file" without reading the frames.

Every file is checked by :func:`app.io.c3d.binary.inspect_c3d` before ezc3d
opens it, because ezc3d can crash on garbage and silently returns fewer
frames from a truncated file.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import ezc3d
import numpy as np

from app.core.motion import LENGTH_UNITS, MarkerMotion, Provenance
from app.io.c3d.binary import C3dLayout, inspect_c3d
from app.io.c3d.labels import clean_labels, declared_units, normalise_units, raw_point_labels, split_points, subjects
from app.io.errors import MotionFileError


def _first_number(values, default=0.0) -> float:
    return float(values[0]) if values else default


def _point_rate(layout: C3dLayout) -> float:
    rate = _first_number(layout.param("POINT", "RATE"), 0.0)
    return rate if rate > 0 else layout.header_rate


def _what_else(layout: C3dLayout) -> str:
    """Words for the non-point content of a file, e.g. '16 analog channels at 1000 Hz'."""
    parts = []
    n_rot = int(_first_number(layout.param("ROTATION", "USED"), 0))
    if n_rot:
        parts.append(f"{n_rot} segment rotations")
    n_analog = int(_first_number(layout.param("ANALOG", "USED"), 0))
    if n_analog:
        rate = _first_number(layout.param("ANALOG", "RATE"), 0.0)
        parts.append(f"{n_analog} analog channels" + (f" at {rate:g} Hz" if rate > 0 else ""))
    return " and ".join(parts)


def _point_units(layout: C3dLayout) -> tuple[str, bool]:
    """(unit key, assumed) for the file's points; MotionFileError for unknown units."""
    values = layout.param("POINT", "UNITS")
    unit = normalise_units(values)
    if unit is not None:
        return unit, False
    written = declared_units(values)
    if written:
        raise MotionFileError(layout.path, f"unsupported POINT:UNITS {written!r}; xmodal reads mm, cm and m")
    return "mm", True  # the C3D default when a writer leaves the parameter empty


def _points(layout: C3dLayout, n_points: int) -> tuple[list[int], tuple[str, ...], dict[str, str]]:
    """(marker columns, marker labels, model output name -> kind) of the first ``n_points`` points."""
    raw = raw_point_labels(layout.parameters, n_points)
    markers, outputs = split_points(layout.parameters, raw)
    output_names = clean_labels([raw[i] for i in outputs])
    return markers, clean_labels([raw[i] for i in markers]), dict(zip(output_names, outputs.values()))


def _model_outputs_text(outputs: dict[str, str]) -> str:
    """e.g. '11 model outputs (angles)'; '' without any."""
    if not outputs:
        return ""
    kinds = ", ".join(f"{kind}s" for kind in dict.fromkeys(outputs.values()))
    return f"{len(outputs)} model output{'s' if len(outputs) != 1 else ''} ({kinds})"


def _no_marker_points(layout: C3dLayout, outputs: dict[str, str]) -> None:
    other = " and ".join(part for part in (_model_outputs_text(outputs), _what_else(layout)) if part)
    raise MotionFileError(layout.path, "the file holds no 3D marker points" + (f" (only {other})" if other else ""))


def _summary(layout: C3dLayout) -> dict:
    raw = raw_point_labels(layout.parameters, layout.n_points)
    names = subjects(layout.parameters, raw)
    units, assumed = _point_units(layout) if layout.n_points else ("", False)
    _, labels, outputs = _points(layout, layout.n_points)
    return {
        "frames": layout.n_frames, "declared_frames": layout.declared_frames,
        "rate": _point_rate(layout), "labels": labels, "model_outputs": outputs, "units": units,
        "units_assumed": assumed, "first_frame": layout.first_frame,
        "n_points": layout.n_points, "raw_labels": tuple(raw), "subjects": names,
        "other_content": _what_else(layout), "processor": layout.processor,
    }


def read_c3d_header(path: str | Path) -> dict:
    """What a C3D file holds, without reading its frames.

    Returns
    -------
    dict
        ``frames`` (int), ``rate`` (Hz), ``labels`` (tuple of str, as
        :func:`read_c3d` names them: markers only), ``model_outputs`` (dict, name -> kind such as
        ``"angle"``, of the points that are model outputs), ``units`` (``"mm"``/``"cm"``/``"m"`` as
        stored, ``""`` without points), ``first_frame`` (int, zero-based),
        plus ``declared_frames`` (more than ``frames`` when the data stops
        early on a frame boundary), ``n_points``, ``raw_labels``, ``subjects``, ``units_assumed``,
        ``other_content`` (e.g. ``"16 analog channels at 1000 Hz"``) and
        ``processor``.

    Raises
    ------
    MotionFileError
        When the file is missing, not a C3D, damaged or truncated.
    """
    return _summary(inspect_c3d(path))


def read_c3d(path: str | Path) -> MarkerMotion:
    """Read the 3D marker points of a C3D file.

    Returns
    -------
    MarkerMotion
        ``positions`` (T, M, 3) in metres (``units="m"``), NaN where a marker
        is missing (negative residual, all coordinates exactly zero, or NaN);
        labels without subject prefixes; ``rate`` = POINT:RATE in Hz;
        ``first_frame`` from the header.  Analog data is ignored; points that
        are model outputs are left out and named in
        ``provenance.details["model_outputs"]`` (name -> kind).

    Raises
    ------
    MotionFileError
        Missing, empty, not a C3D, damaged, truncated, holding no 3D points,
        or with units other than mm/cm/m.
    """
    layout = inspect_c3d(path)
    markers, _, outputs = _points(layout, layout.n_points)
    if not markers or _first_number(layout.param("POINT", "USED"), 1) == 0:
        _no_marker_points(layout, outputs)
    if layout.n_frames == 0:
        raise MotionFileError(layout.path, "the file holds no frames of 3D marker points")
    info = _summary(layout)
    if not info["rate"] > 0:
        raise MotionFileError(layout.path, "the file gives no point frame rate (POINT:RATE is 0)")
    try:
        c3d = ezc3d.c3d(str(layout.path))
    except Exception as exc:  # ezc3d raises RuntimeError/OSError/IndexError with C++ messages
        raise MotionFileError(layout.path, f"ezc3d cannot read this C3D file ({exc})") from exc
    points = np.asarray(c3d["data"]["points"], dtype=float)  # (4, M, T), row 3 is homogeneous 1
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float)  # (1, M, T)
    if points.shape[2] < layout.n_frames:
        raise MotionFileError(layout.path, f"the file is truncated: {points.shape[2]} of {layout.n_frames} "
                                           "frames could be read")
    if points.shape[1] != layout.n_points:  # ezc3d read another number of points than the header says
        markers, labels, outputs = _points(layout, points.shape[1])
    else:
        labels, outputs = info["labels"], info["model_outputs"]
    if not markers:
        _no_marker_points(layout, outputs)
    # model outputs (angles in degrees, forces...) are not positions: drawn, they would sit at the origin
    positions = np.transpose(points[:3, markers], (2, 1, 0))  # (T, M, 3)
    missing = ((~np.isfinite(positions)).any(axis=2) | np.all(positions == 0.0, axis=2)  # inf: missing too
               | (residuals[0][markers].T < 0))
    positions = np.where(missing[:, :, None], np.nan, positions) * LENGTH_UNITS[info["units"]]
    first_frame = int(c3d["header"]["points"]["first_frame"])
    names = info["subjects"]
    provenance = Provenance(
        source=str(layout.path), format="c3d", subject=", ".join(names) or None,
        details={"first_frame": first_frame, "file_units": info["units"], "units_assumed": info["units_assumed"],
                 "raw_labels": info["raw_labels"], "subjects": names, "missing_fraction": float(missing.mean()),
                 "other_content": info["other_content"], "declared_frames": layout.declared_frames,
                 "model_outputs": outputs})
    return MarkerMotion(positions=positions, labels=labels, rate=info["rate"], provenance=provenance,
                        first_frame=first_frame, units="m")


def write_c3d(motion: MarkerMotion, path: str | Path, *, units: str = "mm") -> Path:
    """Write ``motion`` as a C3D file with float coordinates in ``units``.

    Gaps (NaN) are written the C3D way: coordinates 0 and residual -1.  The
    file is written beside ``path`` under a temporary name and then renamed,
    so a failed write never leaves half a file at ``path``.

    Parameters
    ----------
    motion : MarkerMotion
        At least one frame and one marker.
    path : str or Path
        Destination; any extension is kept as given.
    units : {"mm", "cm", "m"}
        POINT:UNITS of the written coordinates.

    Returns
    -------
    Path
        ``path``, for chaining (``read_c3d(write_c3d(m, p))``).
    """
    if units not in LENGTH_UNITS:
        raise ValueError(f"unknown length unit {units!r}; use one of {sorted(LENGTH_UNITS)}")
    if motion.n_frames == 0 or motion.n_markers == 0:
        raise ValueError("a C3D file needs at least one frame and one marker")
    path = Path(path)
    pos = np.asarray(motion.in_units(units).positions, dtype=float)  # (T, M, 3)
    gaps = np.isnan(pos).any(axis=2)  # (T, M)
    points = np.ones((4, motion.n_markers, motion.n_frames))
    points[:3] = np.transpose(np.where(gaps[:, :, None], 0.0, pos), (2, 1, 0))
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = np.array([motion.rate])
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(motion.labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [units]
    if motion.provenance.subject:
        c3d.add_parameter("SUBJECTS", "NAMES", [s.strip() for s in motion.provenance.subject.split(",")])
    c3d["header"]["points"]["first_frame"] = int(motion.first_frame)
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"]["residuals"] = np.where(gaps.T, -1.0, 0.0)[None]
    c3d["data"]["meta_points"]["camera_masks"] = np.zeros((7, motion.n_markers, motion.n_frames), dtype=bool)
    tmp = None
    try:
        # ezc3d appends ".c3d" to names without it, so the temporary name ends in .c3d.
        # A unique name rather than mkstemp, whose 0600 mode would stick to the result.
        tmp = str(path.parent / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.c3d")
        c3d.write(tmp)
        os.replace(tmp, path)
    except Exception as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        problem = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise MotionFileError(path, f"the C3D file could not be written ({problem})") from exc
    return path
