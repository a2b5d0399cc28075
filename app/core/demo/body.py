"""Kinematic body model of the synthetic performer.

Fifteen rigid segments in a tree rooted at the pelvis.  Every segment frame
has its origin at the segment's proximal joint and, in the neutral pose (the
performer standing upright, facing +X), is parallel to the global frame:
x forward, y to the performer's left, z up (the project's Z-up convention).

A pose is a set of named angle *channels* (radians), ``"<segment>.<dof>"`` with
dof one of ``flex``, ``abd``, ``twist``, plus root channels ``root.x``,
``root.y``, ``root.z`` (metres, relative to the standing pelvis position) and
``root.yaw``, ``root.pitch``, ``root.roll``.  Signs are anatomical so motion
code reads naturally: positive ``flex`` moves an arm or thigh forward, bends
the knee backward, bends the trunk forward and lifts the toes; positive ``abd``
moves a limb away from the midline (trunk/head: bend to the left); positive
``twist`` is internal rotation (trunk/head: turn to the left, pronation for the
forearms).  A segment's local rotation is ``Rx(abd) Ry(flex) Rz(twist)``
(intrinsic x-y-z).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

# name, parent, joint offset in the parent frame (m, for body_scale 1), length (m)
_SEGMENTS = (
    ("pelvis", None, (0.0, 0.0, 0.0), 0.10),
    ("thorax", "pelvis", (-0.02, 0.0, 0.10), 0.44),
    ("head", "thorax", (0.0, 0.0, 0.44), 0.25),
    ("left_upper_arm", "thorax", (-0.01, 0.19, 0.38), 0.30),
    ("left_lower_arm", "left_upper_arm", (0.0, 0.0, -0.30), 0.26),
    ("left_hand", "left_lower_arm", (0.0, 0.0, -0.26), 0.18),
    ("right_upper_arm", "thorax", (-0.01, -0.19, 0.38), 0.30),
    ("right_lower_arm", "right_upper_arm", (0.0, 0.0, -0.30), 0.26),
    ("right_hand", "right_lower_arm", (0.0, 0.0, -0.26), 0.18),
    ("left_thigh", "pelvis", (0.0, 0.09, 0.0), 0.44),
    ("left_shank", "left_thigh", (0.0, 0.0, -0.44), 0.42),
    ("left_foot", "left_shank", (0.0, 0.0, -0.42), 0.08),
    ("right_thigh", "pelvis", (0.0, -0.09, 0.0), 0.44),
    ("right_shank", "right_thigh", (0.0, 0.0, -0.44), 0.42),
    ("right_foot", "right_shank", (0.0, 0.0, -0.42), 0.08),
)

# Sign of (abd, flex, twist) about the segment's (x, y, z) axes, see module docstring.
_SIGNS = {
    "thorax": (-1, 1, 1), "head": (-1, 1, 1),
    "left_upper_arm": (1, -1, -1), "right_upper_arm": (-1, -1, 1),
    "left_lower_arm": (1, -1, -1), "right_lower_arm": (-1, -1, 1),
    "left_hand": (1, -1, -1), "right_hand": (-1, -1, 1),
    "left_thigh": (1, -1, -1), "right_thigh": (-1, -1, 1),
    "left_shank": (1, 1, -1), "right_shank": (-1, 1, 1),
    "left_foot": (1, -1, -1), "right_foot": (-1, -1, 1),
}

# Segment lengths that vary together between individuals (left and right alike).
_PROPORTION_GROUPS = {"trunk": ("thorax", "head"), "arm": ("upper_arm", "lower_arm", "hand"),
                      "leg": ("thigh", "shank")}

ANKLE_HEIGHT = 0.08
"""Height of the ankle joint above the floor when standing, metres (body_scale 1)."""

ROOT_CHANNELS = ("root.x", "root.y", "root.z", "root.yaw", "root.pitch", "root.roll")


@dataclass(frozen=True, eq=False)
class BodyModel:
    """Segment tree with lengths, joint offsets and the performer's stance.

    Parameters
    ----------
    names : tuple of str
        S segment names, ``names[0] == "pelvis"`` (the root).
    parents : tuple of int
        Parent index per segment, -1 for the root; parents come first.
    offsets : (S, 3) float
        Joint position of each segment in its parent's frame, metres.
    lengths : (S, 3) float
        Segment length along its main axis, metres.
    scale : float
        The ``body_scale`` the model was built with (1 = about 1.75 m tall).
    stance : mapping of str to float
        Channel values of quiet standing (radians), added to every pose.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    lengths: np.ndarray
    scale: float
    stance: Mapping[str, float]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def length(self, name: str) -> float:
        return float(self.lengths[self.index(name)])

    @property
    def standing_pelvis_height(self) -> float:
        """Height of the pelvis origin (between the hip joints) when standing, m."""
        return float(ANKLE_HEIGHT * self.scale + self.length("left_thigh") + self.length("left_shank"))


def make_body(body_scale: float = 1.0, seed: int | None = None) -> BodyModel:
    """Build a performer.

    Parameters
    ----------
    body_scale : float
        Overall size; 1.0 is an adult of about 1.75 m.
    seed : int or None
        If given, trunk, arm and leg proportions vary by a few per cent and the
        stance (arm hang, elbow bend) varies slightly, reproducibly.

    Returns
    -------
    BodyModel
    """
    if not np.isfinite(body_scale) or body_scale <= 0:
        raise ValueError(f"body_scale must be a positive number, got {body_scale!r}")
    rng = np.random.default_rng(seed) if seed is not None else None
    factors = {g: 1.0 + (rng.normal(0.0, 0.025) if rng else 0.0) for g in _PROPORTION_GROUPS}
    names = tuple(s[0] for s in _SEGMENTS)
    offsets = np.array([s[2] for s in _SEGMENTS], dtype=float) * body_scale
    lengths = np.array([s[3] for s in _SEGMENTS], dtype=float) * body_scale
    for i, name in enumerate(names):
        for group, members in _PROPORTION_GROUPS.items():
            if any(name.endswith(m) for m in members):
                lengths[i] *= factors[group]
    # A child's joint sits at the end of its parent's main axis: keep them consistent.
    for i, (name, parent, _, _) in enumerate(_SEGMENTS):
        if parent in ("left_upper_arm", "right_upper_arm", "left_lower_arm", "right_lower_arm",
                      "left_thigh", "right_thigh", "left_shank", "right_shank"):
            offsets[i] = (0.0, 0.0, -lengths[names.index(parent)])
        if name == "head":
            offsets[i] = (0.0, 0.0, lengths[names.index("thorax")])
    jitter = (lambda s: rng.normal(0.0, s)) if rng else (lambda s: 0.0)
    stance = {
        "left_upper_arm.abd": np.radians(6.0 + jitter(1.5)),
        "right_upper_arm.abd": np.radians(6.0 + jitter(1.5)),
        "left_lower_arm.flex": np.radians(12.0 + jitter(3.0)),
        "right_lower_arm.flex": np.radians(12.0 + jitter(3.0)),
        "left_thigh.abd": np.radians(2.0), "right_thigh.abd": np.radians(2.0),
    }
    parents = tuple(-1 if s[1] is None else names.index(s[1]) for s in _SEGMENTS)
    offsets.setflags(write=False)
    lengths.setflags(write=False)
    return BodyModel(names, parents, offsets, lengths, float(body_scale), stance)


@dataclass(frozen=True, eq=False)
class SegmentPoses:
    """Global pose of every segment at N instants.

    Parameters
    ----------
    origins : (N, S, 3) float
        Segment origins (proximal joints) in the global frame, metres.
    rotations : (N, S, 3, 3) float
        Segment -> global rotation matrices (columns are the segment axes).
    """

    origins: np.ndarray
    rotations: np.ndarray

    def points(self, segment: int, local: np.ndarray) -> np.ndarray:
        """(N, K, 3) global positions of (K, 3) points fixed in ``segment``."""
        rot = self.rotations[:, segment]
        return self.origins[:, segment, None, :] + np.einsum("nij,kj->nki", rot, local)


def _intrinsic_xyz(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``Rx(a) Ry(b) Rz(c)`` as (..., 3, 3) matrices.

    Equal to ``Rotation.from_euler("XYZ", ...)`` (a test checks it) but written
    out because forward kinematics builds tens of thousands of these per take
    and the closed form is several times faster.
    """
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    return np.stack([
        np.stack([cb * cc, -cb * sc, sb], axis=-1),
        np.stack([sa * sb * cc + ca * sc, ca * cc - sa * sb * sc, -sa * cb], axis=-1),
        np.stack([sa * sc - ca * sb * cc, ca * sb * sc + sa * cc, ca * cb], axis=-1),
    ], axis=-2)


def forward_kinematics(body: BodyModel, channels: Mapping[str, np.ndarray], n: int) -> SegmentPoses:
    """Segment poses from channel values.

    Parameters
    ----------
    body : BodyModel
    channels : mapping of str to (N,) float
        Angle channels in radians, root translation in metres; missing channels
        are zero.  The body's stance is added.
    n : int
        Number of instants N.

    Returns
    -------
    SegmentPoses
    """
    def value(name: str) -> np.ndarray:
        base = channels.get(name)
        arr = np.zeros(n) if base is None else np.broadcast_to(np.asarray(base, dtype=float), (n,))
        return arr + body.stance.get(name, 0.0)

    s = len(body.names)
    angles = np.empty((s - 1, n, 3))
    for k, name in enumerate(body.names[1:]):
        sa, sf, st = _SIGNS[name]
        angles[k] = np.stack([sa * value(f"{name}.abd"), sf * value(f"{name}.flex"),
                              st * value(f"{name}.twist")], axis=1)
    local = _intrinsic_xyz(angles[..., 0], angles[..., 1], angles[..., 2])
    root_rot = Rotation.from_euler(
        "ZYX", np.stack([value("root.yaw"), value("root.pitch"), value("root.roll")], axis=1)).as_matrix()
    rotations = np.empty((n, s, 3, 3))
    origins = np.empty((n, s, 3))
    rotations[:, 0] = root_rot
    origins[:, 0] = np.stack([value("root.x"), value("root.y"),
                              value("root.z") + body.standing_pelvis_height], axis=1)
    for j in range(1, s):
        p = body.parents[j]
        rotations[:, j] = rotations[:, p] @ local[j - 1]
        origins[:, j] = origins[:, p] + rotations[:, p] @ body.offsets[j]
    return SegmentPoses(origins, rotations)
