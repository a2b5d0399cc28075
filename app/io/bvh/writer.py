"""Writing a :class:`~app.core.dof_motion.DofMotion` (an ASF skeleton's dof values) as BVH.

BVH places a joint node at the *start* of each segment and rotates the
offsets of its children; an ASF bone ``b`` rotates its own vector
``directions[b] * lengths[b]``.  So the BVH node of bone ``b`` sits at the end
of its parent: its ``OFFSET`` is the parent's bone vector, its rotation the
bone's ``L_b = C_b M_b C_b⁻¹`` (the dof rotation in global axes, relative to
the parent; :mod:`app.core.kinematics`), and a leaf bone ends in an
``End Site`` at its own vector.  The rest pose (all channels zero) is the
ASF's rest pose and forward kinematics of the file gives the project's joint
positions (checked by tests/io/test_bvh_writer.py through the ``bvh`` package).

Conventions of the file (those of the CMU BVH conversions and of Blender's
importer defaults): Y up (the ASF's own global frame, ``A⁻¹`` of the project's
Z-up, :data:`~app.io.acclaim.asf.ASF_TO_ZUP`), lengths in centimetres, every
node three rotation channels ``Zrotation Xrotation Yrotation`` in degrees
(``R = Rz Rx Ry``, intrinsic, as BVH readers compose them; bones with fewer
dofs still need three, since their axes are not the global ones), the root
three position channels before them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.dof_motion import DofMotion, euler_angles
from app.io.acclaim.asf import ASF_TO_ZUP
from app.io.atomic import atomic_write

ORDER = "ZXY"
"""Rotation channel order of every node (intrinsic, as BVH composes them)."""


def _num(value: float) -> str:
    return f"{float(value):.10g}"


def bvh_rotations(motion: DofMotion) -> np.ndarray:
    """(T, B, 4) per node, the rotation relative to its parent in the BVH (Y-up) frame.

    Node 0 (the root) is the root's global rotation ``C_root M_root C_root⁻¹``.
    """
    sk = motion.skeleton
    local = motion.bone_rotations()
    t, b = local.shape[:2]
    axes = Rotation.from_quat(np.tile(sk.axes, (t, 1)), scalar_first=True)
    dof = Rotation.from_quat(local.reshape(-1, 4), scalar_first=True)
    to_y = Rotation.from_quat(np.tile(ASF_TO_ZUP.inv().as_quat(scalar_first=True), (t * b, 1)), scalar_first=True)
    global_axes = to_y * axes * dof * axes.inv() * to_y.inv()
    return global_axes.as_quat(scalar_first=True).reshape(t, b, 4)


def channel_values(motion: DofMotion, scale: float = 100.0) -> np.ndarray:
    """(T, 3 + 3 B) the MOTION rows: root position (``scale`` × metres, Y up), then each node's angles."""
    quats = bvh_rotations(motion)
    t, b = quats.shape[:2]
    angles = np.unwrap(euler_angles(quats, ORDER), axis=0)  # continuous tracks: no 360° jumps to interpolate over
    angles = np.degrees(angles)
    position = np.asarray(motion.root_positions) @ ASF_TO_ZUP.as_matrix() * scale  # A⁻¹ p as rows
    return np.hstack([position, angles.reshape(t, 3 * b)])


def hierarchy_lines(motion: DofMotion, scale: float = 100.0) -> list[str]:
    """The HIERARCHY section: one node per bone, depth first (:func:`node_order`)."""
    sk = motion.skeleton
    vectors = (sk.directions * sk.lengths[:, None]) @ ASF_TO_ZUP.as_matrix() * scale
    children = {b: [c for c in range(sk.n_bones) if sk.parents[c] == b] for b in range(sk.n_bones)}
    rotations = " ".join(f"{axis}rotation" for axis in ORDER)
    lines = ["HIERARCHY"]

    def node(b: int, depth: int) -> None:
        pad = "  " * depth
        parent = sk.parents[b]
        offset = np.zeros(3) if parent < 0 else vectors[parent]
        lines.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {sk.names[b]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET " + " ".join(_num(v) for v in offset))
        lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rotations}" if parent < 0
                     else f"{pad}  CHANNELS 3 {rotations}")
        for c in children[b]:
            node(c, depth + 1)
        if not children[b]:
            lines.extend([f"{pad}  End Site", f"{pad}  {{",
                          f"{pad}    OFFSET " + " ".join(_num(v) for v in vectors[b]), f"{pad}  }}"])
        lines.append(f"{pad}}}")

    node(0, 0)
    return lines


def node_order(skeleton) -> list[int]:
    """Bones depth first, children in bone order: the order of the file's nodes and channels
    (bone order itself for skeletons read from an ASF)."""
    order = []

    def visit(b):
        order.append(b)
        for c in range(skeleton.n_bones):
            if skeleton.parents[c] == b:
                visit(c)

    visit(0)
    return order


def write_bvh(path: str | Path, motion: DofMotion, scale: float = 100.0) -> Path:
    """Write ``motion`` to ``path`` as BVH, atomically.

    Parameters
    ----------
    path : str or Path
    motion : DofMotion
    scale : float
        File units per metre (100: centimetres).
    """
    path = Path(path)
    values = channel_values(motion, scale)
    cols = np.concatenate([np.arange(3)] + [3 + 3 * b + np.arange(3) for b in node_order(motion.skeleton)])
    with atomic_write(path, newline="\n") as handle:
        handle.write("\n".join(hierarchy_lines(motion, scale)) + "\n")
        handle.write(f"MOTION\nFrames: {motion.n_frames}\nFrame Time: {1.0 / motion.rate:.8f}\n")
        for row in values[:, cols]:
            handle.write(" ".join(_num(v) for v in row) + "\n")
    return path
