"""Writing a :class:`~app.core.skeleton.Skeleton` as an Acclaim ASF file that :func:`~app.io.acclaim.asf.read_asf`
reads back to the same skeleton.

The inverse of the reader's conversions: directions and axis frames go back
from the project's Z-up frame to the ASF's Y-up frame (``A⁻¹``, with ``A`` =
:data:`~app.io.acclaim.asf.ASF_TO_ZUP`), lengths from metres to ASF units
(``:units length`` from the skeleton's provenance, else 0.45 as HDM05 and CMU),
angles in degrees.  Limits and bone ids are kept when the skeleton was read
from an ASF (its ``provenance.details``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.dof_motion import euler_angles
from app.core.skeleton import Skeleton
from app.io.acclaim.asf import ASF_TO_ZUP, metres_per_unit
from app.io.atomic import write_text_atomic

DEFAULT_LENGTH_UNIT = 0.45
_TO_ASF = ASF_TO_ZUP.inv().as_matrix()  # Z-up -> the ASF's Y-up, on row vectors as ``_TO_ASF @ v``


def _num(value: float) -> str:
    return f"{float(value):.10g}"


def _axis_line(axis_zup: np.ndarray) -> str:
    """``axis ax ay az XYZ`` (degrees, fixed axes x then y then z) of a Z-up axis frame."""
    rotation = ASF_TO_ZUP.inv() * Rotation.from_quat(np.array(axis_zup, dtype=float), scalar_first=True)
    return " ".join(_num(a) for a in euler_angles(rotation.as_quat(scalar_first=True), "xyz", True)) + " XYZ"


def _limits(limits, dofs, angle_unit: str) -> list[str]:
    if not limits:
        return []
    scale = 1.0 if angle_unit == "deg" else 180.0 / np.pi
    out = []
    for k, (low, high) in enumerate(limits[:len(dofs)]):
        out.append(f"    {'limits ' if k == 0 else '       '}({_num(low * scale)} {_num(high * scale)})")
    return out


def asf_text(skeleton: Skeleton, name: str = "xmodal") -> str:
    """The ASF text of ``skeleton`` (degrees; the length unit of its source ASF, else 0.45)."""
    details = skeleton.provenance.details
    length_unit = float(details.get("length_unit", DEFAULT_LENGTH_UNIT))
    scale = metres_per_unit(length_unit)
    angle_unit = details.get("angle_unit", "deg")
    limits = details.get("limits", {})
    ids = details.get("asf_ids", {})
    root_position = _TO_ASF @ np.asarray(details.get("root_position_m", (0.0, 0.0, 0.0)), dtype=float) / scale
    root_orientation = _axis_line(skeleton.axes[0]).rsplit(" ", 1)[0]
    lines = ["# ASF written by xmodal", ":version 1.10", f":name {name}", ":units", "  mass 1.0",
             f"  length {_num(length_unit)}", "  angle deg", ":documentation", "  skeleton of "
             + str(skeleton.provenance.source), ":root",
             "   order " + " ".join(d.upper() for d in skeleton.dofs[0]), "   axis XYZ",
             "   position " + " ".join(_num(v) for v in root_position),
             "   orientation " + root_orientation, ":bonedata"]
    for b in range(1, skeleton.n_bones):
        bone = skeleton.names[b]
        direction = _TO_ASF @ skeleton.directions[b]
        lines += ["  begin", f"     id {ids.get(bone) or b}", f"     name {bone}",
                  "     direction " + " ".join(_num(v) for v in direction),
                  f"     length {_num(skeleton.lengths[b] / scale)}", f"     axis {_axis_line(skeleton.axes[b])}"]
        if skeleton.dofs[b]:
            lines.append("    dof " + " ".join(skeleton.dofs[b]))
            lines += _limits(limits.get(bone), skeleton.dofs[b], angle_unit)
        lines.append("  end")
    lines += [":hierarchy", "  begin"]
    for parent in range(skeleton.n_bones):
        kids = [skeleton.names[c] for c in range(skeleton.n_bones) if skeleton.parents[c] == parent]
        if kids:
            lines.append(f"    {skeleton.names[parent]} " + " ".join(kids))
    lines += ["  end", ""]
    return "\n".join(lines)


def write_asf(path: str | Path, skeleton: Skeleton, name: str = "xmodal") -> Path:
    """Write ``skeleton`` to ``path`` atomically (:func:`asf_text`); returns ``path``."""
    return write_text_atomic(path, asf_text(skeleton, name))
