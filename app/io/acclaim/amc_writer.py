"""Writing a :class:`~app.core.dof_motion.DofMotion` as an Acclaim AMC file.

The inverse of :func:`app.io.acclaim.amc.read_amc` for the skeleton the file is
written for: ``:FULLY-SPECIFIED``, ``:DEGREES``, frames numbered from 1; the
root line in the ASF's root order, its translation ``t = A⁻¹ (p - p₀) / s``
(``A`` the Y-up to Z-up rotation, ``p₀`` the ASF root position, ``s`` metres
per ASF unit), its angles the Euler angles of ``M_root`` in the root's dof
order; every bone with dofs one line of its angles in degrees.  Ten
significant digits keep a round trip within 1e-6 degrees.

AMC has no field for the frame rate; readers take it from the name (HDM05's
``..._120.amc``) or assume 120 Hz, so the rate is written as the comment
``# frame rate: 100 Hz``, which :func:`~app.io.acclaim.amc.read_amc` honours.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.core.dof_motion import DofMotion
from app.io.acclaim.asf import ASF_TO_ZUP
from app.io.atomic import atomic_write

RATE_COMMENT = "# frame rate:"


def _row(values) -> str:
    return " ".join(f"{float(v):.10g}" for v in values)


def amc_lines(motion: DofMotion, asf_name: str = "skeleton.asf"):
    """The lines of the AMC text of ``motion`` (a generator, for long takes)."""
    sk = motion.skeleton
    details = sk.provenance.details
    scale = details.get("metres_per_unit", 0.0254 / 0.45)
    offset = np.asarray(details.get("root_position_m", (0.0, 0.0, 0.0)))
    translation = (np.asarray(motion.root_positions) - offset) @ ASF_TO_ZUP.as_matrix() / scale  # A⁻¹ = Aᵀ
    root_angles = np.degrees(motion.root_angles())
    root_columns = []
    rot = iter(range(root_angles.shape[1]))
    for dof in sk.dofs[0]:
        root_columns.append(translation[:, "xyz".index(dof[1])] if dof.startswith("t")
                            else root_angles[:, next(rot)])
    root = np.column_stack(root_columns) if root_columns else np.zeros((motion.n_frames, 0))
    bones = [(sk.names[b], np.degrees(motion.angles[b])) for b in range(1, sk.n_bones)
             if motion.angles[b] is not None]
    yield f"#!OML:ASF {asf_name}"
    yield f"{RATE_COMMENT} {motion.rate:g} Hz"
    yield ":FULLY-SPECIFIED"
    yield ":DEGREES"
    for t in range(motion.n_frames):
        yield str(t + 1)
        yield "root " + _row(root[t])
        for name, values in bones:
            yield f"{name} {_row(values[t])}"


def write_amc(path: str | Path, motion: DofMotion, asf_name: str | None = None) -> Path:
    """Write ``motion`` to ``path`` atomically; ``asf_name`` goes in the header (default the skeleton's file)."""
    path = Path(path)
    name = asf_name or Path(str(motion.skeleton.provenance.source)).name
    with atomic_write(path, encoding="latin-1", newline="\n") as handle:
        for line in amc_lines(motion, name):
            handle.write(line + "\n")
    return path
