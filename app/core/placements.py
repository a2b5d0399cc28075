"""How a virtual sensor sits on a limb: placement rules as plain data.

A placement says where a sensor's origin is and how its axes are built, from
markers (:class:`MarkerPlacement`) or from a skeleton bone
(:class:`BonePlacement`), plus a fixed mounting rotation.  The rules are read
from TOML files in ``resources/placements`` by :mod:`app.io.placements`, so a
lab can describe its own marker set or strapping without code; this module only
holds the parsed, validated form and turns axis pairs into frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

AXES = ("x", "y", "z")

# The paper's sensors s1..s5 (Sect. 3): hip, left/right lower arm, left/right lower leg.
PAPER_SENSORS = ("hip", "left_lower_arm", "right_lower_arm", "left_lower_leg", "right_lower_leg")


def mounting_quaternion(euler_xyz_deg) -> np.ndarray:
    """(4,) ``(w, x, y, z)`` of a mounting given as extrinsic x-y-z Euler angles in degrees."""
    from scipy.spatial.transform import Rotation  # on first use: keeps `xmodal --help` quick

    return Rotation.from_euler("xyz", np.asarray(euler_xyz_deg, dtype=float), degrees=True).as_quat(
        canonical=True, scalar_first=True)


@dataclass(frozen=True)
class AxisRule:
    """Sensor axis ``axis`` points from the mean of ``start`` to the mean of ``end``.

    For bone placements ``start`` is empty and ``end`` holds either the word
    ``"bone"`` (along the bone) or three numbers: a direction in bone-local
    coordinates.
    """

    axis: str
    start: tuple[str, ...]
    end: tuple

    def __post_init__(self):
        if self.axis not in AXES:
            raise ValueError(f"axis must be one of {AXES}, got {self.axis!r}")


@dataclass(frozen=True)
class MarkerPlacement:
    """A sensor frame built from marker positions (see resources/placements)."""

    name: str
    limb: str
    origin: tuple[str, ...]
    origin_weights: tuple[float, ...]
    primary: AxisRule
    secondary: AxisRule
    mounting: tuple[float, float, float, float]

    @property
    def markers(self) -> tuple[str, ...]:
        """Every marker the rule needs."""
        names = self.origin + self.primary.start + self.primary.end + self.secondary.start + self.secondary.end
        return tuple(dict.fromkeys(names))


@dataclass(frozen=True)
class BonePlacement:
    """A sensor frame attached to a skeleton bone.

    ``bone`` carries the origin (``along`` = 0 at its proximal joint, 1 at its
    distal joint); ``frame_bone`` (often the same bone) carries the axes, so a
    forearm sensor can follow the wrist's twist bone.
    """

    name: str
    limb: str
    bone: str
    along: float
    frame_bone: str
    primary: AxisRule
    secondary: AxisRule
    mounting: tuple[float, float, float, float]


@dataclass(frozen=True)
class PlacementSet:
    """A named set of sensor placements, all of one kind (markers or bones)."""

    name: str
    kind: str
    sensors: tuple
    source: str = ""
    #: marker -> the marker that stands in for it when a file lacks it (Plug-in Gait's SACR for LPSI/RPSI)
    substitutes: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        if self.kind not in ("markers", "bones"):
            raise ValueError(f"placement kind must be 'markers' or 'bones', got {self.kind!r}")
        names = [s.name for s in self.sensors]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate sensor names in placement {self.name!r}: {names}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sensors)

    @property
    def markers(self) -> tuple[str, ...]:
        """Every marker the set needs (empty for bone placements), in first-use order."""
        names = [m for s in self.sensors if isinstance(s, MarkerPlacement) for m in s.markers]
        return tuple(dict.fromkeys(names))

    def missing_markers(self, labels) -> tuple[str, ...]:
        """Markers this set needs that ``labels`` lacks, after substitutes."""
        have = set(labels)
        return tuple(m for m in self.markers if m not in have and self.substitutes.get(m) not in have)

    def for_labels(self, labels) -> "PlacementSet":
        """The set with each missing marker replaced by its substitute where ``labels`` has that one."""
        have = set(labels)
        swap = {m: sub for m, sub in self.substitutes.items() if m not in have and sub in have}
        if not swap or self.kind != "markers":
            return self
        rename = lambda names: tuple(swap.get(n, n) for n in names)  # noqa: E731 - tiny local helper
        sensors = tuple(replace(s, origin=rename(s.origin),
                                primary=replace(s.primary, start=rename(s.primary.start), end=rename(s.primary.end)),
                                secondary=replace(s.secondary, start=rename(s.secondary.start),
                                                  end=rename(s.secondary.end)))
                        for s in self.sensors)
        return replace(self, sensors=sensors)


def frame_from_axes(primary: np.ndarray, secondary: np.ndarray, primary_axis: str,
                    secondary_axis: str) -> np.ndarray:
    """Rotation matrices of frames whose ``primary_axis`` points along
    ``primary`` and whose ``secondary_axis`` is ``secondary`` made orthogonal.

    Parameters
    ----------
    primary, secondary : (T, 3) float
        Direction vectors in the global frame (any length; NaN rows give NaN).
    primary_axis, secondary_axis : {"x", "y", "z"}
        Distinct sensor axes.

    Returns
    -------
    (T, 3, 3) float
        Columns are the sensor x, y, z axes in global coordinates; NaN where a
        vector is missing or the two directions are (nearly) parallel.
    """
    if primary_axis == secondary_axis:
        raise ValueError("primary and secondary axes must differ")
    i, j = AXES.index(primary_axis), AXES.index(secondary_axis)
    k = 3 - i - j
    with np.errstate(invalid="ignore", divide="ignore"):
        e_i = primary / np.linalg.norm(primary, axis=-1, keepdims=True)
        s = secondary - (secondary * e_i).sum(axis=-1, keepdims=True) * e_i
        s_norm = np.linalg.norm(s, axis=-1, keepdims=True)
        sec_norm = np.linalg.norm(secondary, axis=-1, keepdims=True)
        # Nearly parallel axes leave the roll undefined: report a gap, not noise.
        s = np.where(s_norm > 1e-3 * sec_norm, s, np.nan)
        e_j = s / s_norm
    cyclic = (j - i) % 3 == 1  # (x,y), (y,z), (z,x): e_k = e_i × e_j
    e_k = np.cross(e_i, e_j) if cyclic else np.cross(e_j, e_i)
    frames = np.empty(primary.shape[:-1] + (3, 3))
    frames[..., :, i] = e_i
    frames[..., :, j] = e_j
    frames[..., :, k] = e_k
    return frames
