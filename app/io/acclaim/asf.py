"""Acclaim ASF skeleton files (HDM05, CMU) into :class:`app.core.skeleton.Skeleton`.

An ASF file describes a bone hierarchy at its rest pose.  This reader converts
it to the project's conventions (metres, Z up, see :mod:`app.core.motion`):

* **Lengths.**  ``:units length u`` means one file unit is ``1/u`` inches, so
  ``metres = value * 0.0254 / u`` (:func:`metres_per_unit`).  With the usual
  ``u = 0.45`` one unit is 5.644 cm.  Checked against the HDM05 C3D/AMC pair of
  one performance (``HDM_dg_06-03_03_120``): the shank (knee to ankle joint)
  matches LKNE-LANK to 1 mm, the forearm matches LELB-wrist markers to 1-2 cm,
  and the best similarity fit of joints to markers has scale 1.006 (see
  ``docs/asf_amc.md``).
* **Axes.**  ASF is Y up.  The global frame is mapped by the cyclic
  permutation ``(x, y, z)_asf -> (z, x, y)`` (:data:`ASF_TO_ZUP`, a proper
  rotation: +90 degrees about x, then +90 degrees about z).  The data decided
  the heading: the plain ``(x, -z, y)`` left the HDM05 skeleton turned by
  exactly 90.0 degrees about the vertical against its own C3D markers; with
  this mapping the best rigid fit between joint centres and markers is a
  0.2 degree rotation and a 3 cm shift (marker offsets from the joint centres).
  Directions and bone axis frames are stored already rotated, so forward
  kinematics (:mod:`app.core.kinematics`) works directly in the Z-up frame.
* **Axis frames.**  ``axis ax ay az XYZ`` is the rotation ``C`` applying x, then
  y, then z about the fixed global axes (``Rotation.from_euler("xyz")``).

What the AMC reader needs beyond the Skeleton fields (metres per unit, angle
unit, the root's position offset, per-bone limits) is kept in
``skeleton.provenance.details``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.motion import Provenance
from app.core.skeleton import Skeleton
from app.io.acclaim.text import AcclaimText, Line
from app.io.errors import MotionFileError

#: Rotation taking ASF (Y-up) global coordinates into the project's Z-up frame.
ASF_TO_ZUP = Rotation.from_matrix([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

_ROTATION_DOFS = ("rx", "ry", "rz")
_TRANSLATION_DOFS = ("tx", "ty", "tz")


def metres_per_unit(length_unit: float) -> float:
    """Metres per ASF/AMC length unit for ``:units length <length_unit>``."""
    return 0.0254 / length_unit


def read_asf(path: str | Path) -> Skeleton:
    """Read an Acclaim ASF skeleton.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Skeleton
        Bones in depth-first ``:hierarchy`` order (root first), lengths in
        metres, directions and axes in the Z-up global frame.  ``provenance.
        details`` holds ``metres_per_unit``, ``angle_unit`` (``"deg"`` or
        ``"rad"``), ``root_order``, ``root_position_m`` (Z up) and ``limits``
        (bone -> tuple of ``(low, high)`` per dof, in the file's angle unit).

    Raises
    ------
    MotionFileError
        Unreadable file, missing ``:bonedata`` or ``:hierarchy``, malformed
        values (the message names the line).
    """
    text = AcclaimText.load(path, "ASF skeleton")
    sections = text.sections()
    for required in (":bonedata", ":hierarchy"):
        if required not in sections:
            raise MotionFileError(path, f"not a valid ASF skeleton: it has no {required} section")
    units = _parse_units(text, sections.get(":units", []))
    angle_scale = np.pi / 180 if units["angle"] == "deg" else 1.0
    scale = metres_per_unit(units["length"])
    root = _parse_root(text, sections.get(":root", []), angle_scale)
    bones = _parse_bonedata(text, sections[":bonedata"], angle_scale)
    order, parents = _parse_hierarchy(text, sections[":hierarchy"], bones)

    # The root is a zero-length bone at the root position; its axis frame is
    # the ASF root orientation.
    directions, lengths, axes, dofs = [np.zeros(3)], [0.0], [ASF_TO_ZUP * root["axis"]], [root["dofs"]]
    for name in order[1:]:
        bone = bones[name]
        norm = np.linalg.norm(bone["direction"])
        direction = bone["direction"] / norm if norm > 0 else bone["direction"]
        directions.append(ASF_TO_ZUP.apply(direction))
        lengths.append(bone["length"] * scale)
        axes.append(ASF_TO_ZUP * bone["axis"])
        dofs.append(bone["dofs"])
    quats = np.array([r.as_quat(canonical=True, scalar_first=True) for r in axes])
    details = {
        "metres_per_unit": scale,
        "length_unit": units["length"],
        "angle_unit": units["angle"],
        "root_order": root["dofs"],
        "root_position_m": tuple(ASF_TO_ZUP.apply(root["position"] * scale)),
        "limits": {name: bones[name]["limits"] for name in order[1:] if bones[name]["limits"]},
        "asf_ids": {name: bones[name]["id"] for name in order[1:]},
    }
    return Skeleton(names=tuple(order), parents=np.array(parents), directions=np.array(directions),
                    lengths=np.array(lengths), axes=quats, dofs=tuple(dofs),
                    provenance=Provenance(source=str(path), format="asf", subject=_subject(path),
                                          details=details))


def _subject(path) -> str | None:
    stem = Path(path).stem
    parts = stem.split("_")
    return parts[1] if stem.startswith("HDM_") and len(parts) > 1 else stem or None


def _parse_units(text: AcclaimText, lines: list[Line]) -> dict:
    units = {"length": 1.0, "angle": "deg"}
    for line in lines:
        key, *values = line.tokens
        if key == "length":
            units["length"] = text.floats(line, values, 1)[0]
            if not 1e-6 <= units["length"] <= 1e6:  # 1/u inches: beyond these a body is not metres to km
                text.fail(line, "the length unit must be a positive number from 1e-6 to 1e6")
        elif key == "angle":
            unit = values[0].lower() if values else ""
            if unit not in ("deg", "rad"):
                text.fail(line, f"unknown angle unit {unit!r}; expected deg or rad")
            units["angle"] = unit
    return units


def _euler_rotation(text: AcclaimText, line: Line, values: list[str], angle_scale: float) -> Rotation:
    """``ax ay az XYZ`` -> rotation applying the named axes in order, about fixed axes."""
    if len(values) != 4 or sorted(values[3].lower()) != ["x", "y", "z"]:
        text.fail(line, "expected three angles and an order such as XYZ")
    angles = np.array(text.floats(line, values[:3], 3))
    by_axis = dict(zip("xyz", angles * angle_scale))
    order = values[3].lower()
    return Rotation.from_euler(order, [by_axis[a] for a in order])


def _parse_root(text: AcclaimText, lines: list[Line], angle_scale: float) -> dict:
    root = {"dofs": ("tx", "ty", "tz", "rx", "ry", "rz"), "axis_order": "XYZ",
            "position": np.zeros(3), "orientation": (["0", "0", "0"], Line(0, ()))}
    for line in lines:
        key, *values = line.tokens
        if key == "order":
            dofs = tuple(v.lower() for v in values)
            # all six: every AMC root line holds six values, so a shorter order is the skeleton's fault
            if sorted(dofs) != sorted(_ROTATION_DOFS + _TRANSLATION_DOFS):
                text.fail(line, "root order must list each of TX TY TZ RX RY RZ once")
            root["dofs"] = dofs
        elif key == "axis":
            if not values or sorted(values[0].lower()) != ["x", "y", "z"]:
                text.fail(line, "root axis must be an order such as XYZ")
            root["axis_order"] = values[0]
        elif key == "position":
            root["position"] = np.array(text.floats(line, values, 3))
        elif key == "orientation":
            root["orientation"] = (values, line)
    values, line = root["orientation"]
    root["axis"] = _euler_rotation(text, line, values + [root["axis_order"]], angle_scale)
    return root


def _parse_bonedata(text: AcclaimText, lines: list[Line], angle_scale: float) -> dict:
    bones, current = {}, None
    for line in lines:
        key, *values = line.tokens
        if key == "begin":
            current = {"id": None, "name": None, "direction": None, "length": None,
                       "axis": Rotation.identity(), "dofs": (), "limits": (), "line": line}
        elif current is None:
            text.fail(line, f"{key!r} outside a begin ... end bone block")
        elif key == "end":
            _finish_bone(text, current, bones)
            current = None
        elif key == "id":
            current["id"] = values[0] if values else None
        elif key == "name":
            if len(values) != 1:
                text.fail(line, "a bone name must be a single word")
            current["name"] = values[0]
        elif key == "direction":
            current["direction"] = np.array(text.floats(line, values, 3))
        elif key == "length":
            current["length"] = text.floats(line, values, 1)[0]
        elif key == "axis":
            current["axis"] = _euler_rotation(text, line, values, angle_scale)
        elif key == "dof":
            dofs = tuple(v.lower() for v in values)
            unsupported = [d for d in dofs if d not in _ROTATION_DOFS]
            if unsupported:
                text.fail(line, f"dof {' '.join(unsupported)} is not supported (only rx ry rz on bones)")
            current["dofs"] = dofs
        elif key.startswith("(") or (key == "limits"):
            current["limits"] += (_parse_limit(text, line, line.tokens[1:] if key == "limits" else line.tokens),)
        elif key not in ("bodymass", "cofmass"):
            text.fail(line, f"unknown bone field {key!r}")
    if current is not None:
        text.fail(current["line"], "bone block has no matching 'end' (the file may be truncated)")
    return bones


def _parse_limit(text: AcclaimText, line: Line, tokens) -> tuple[float, float]:
    joined = " ".join(tokens).replace("(", " ").replace(")", " ").split()
    low, high = text.floats(line, joined, 2)
    return (low, high)


def _finish_bone(text: AcclaimText, bone: dict, bones: dict) -> None:
    for field in ("name", "direction", "length"):
        if bone[field] is None:
            text.fail(bone["line"], f"bone block has no {field}")
    if bone["name"] in bones or bone["name"] == "root":
        text.fail(bone["line"], f"bone {bone['name']!r} is defined twice")
    if bone["limits"] and len(bone["limits"]) != len(bone["dofs"]):
        text.fail(bone["line"], f"bone {bone['name']!r} has {len(bone['dofs'])} dofs "
                                f"but {len(bone['limits'])} limits")
    bones[bone["name"]] = bone


def _parse_hierarchy(text: AcclaimText, lines: list[Line], bones: dict) -> tuple[list[str], list[int]]:
    children: dict[str, list[str]] = {}
    seen_child = set()
    for line in lines:
        if line.tokens[0] in ("begin", "end"):
            continue
        parent, *kids = line.tokens
        for name in (parent, *kids):
            if name != "root" and name not in bones:
                text.fail(line, f"hierarchy names bone {name!r}, which :bonedata does not define")
        for kid in kids:
            if kid in seen_child or kid == "root":
                text.fail(line, f"bone {kid!r} is given a parent twice")
            seen_child.add(kid)
        children.setdefault(parent, []).extend(kids)
    order, parents, stack = [], [], [("root", -1)]
    while stack:  # depth first, children in the order the hierarchy lists them
        name, parent = stack.pop()
        order.append(name)
        parents.append(parent)
        stack.extend((kid, len(order) - 1) for kid in reversed(children.get(name, [])))
    missing = sorted(set(bones) - set(order))
    if missing:
        raise MotionFileError(text.path, f"bones {', '.join(missing)} are not connected to the root "
                                         "in :hierarchy")
    return order, parents
