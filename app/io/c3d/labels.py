"""Marker names, model outputs and subject names from C3D parameters.

Vicon writes ``Subject:MARKER`` labels; xmodal matches markers by the name
after the last colon, so ``Bastian:LFHD`` and ``Male:LFHD`` are both ``LFHD``.

A C3D "point" is not always a marker: Vicon Nexus and Plug-in Gait also store
model outputs (joint angles in degrees, forces, moments, powers, scalars) as
points, three numbers per frame, and list their labels in POINT:ANGLES,
POINT:FORCES, ... (:data:`MODEL_OUTPUT_GROUPS`).  Read as positions they would
sit near the origin, far from the body; :func:`split_points` keeps them apart.
Modelled markers (POINT:MODELED_MARKERS, e.g. joint centres) are positions and
stay markers.
"""

from __future__ import annotations

from collections import Counter

# Spellings of POINT:UNITS seen in the wild, mapped to app.core.motion.LENGTH_UNITS keys.
_UNIT_ALIASES = {
    "mm": "mm", "millimeter": "mm", "millimeters": "mm", "millimetre": "mm", "millimetres": "mm",
    "cm": "cm", "centimeter": "cm", "centimeters": "cm", "centimetre": "cm", "centimetres": "cm",
    "m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m",
}


# POINT parameters that list labels of model outputs (as Vicon Nexus / Plug-in Gait write them), and what
# each output is.  Only the labels listed there are taken out: a label that merely looks like an angle
# ("LKneeAngles") stays a marker when the file does not say otherwise.
MODEL_OUTPUT_GROUPS = {"ANGLES": "angle", "FORCES": "force", "MOMENTS": "moment", "POWERS": "power",
                       "SCALARS": "scalar", "REACTIONS": "reaction"}


def _short(label: str) -> str:
    return label.rsplit(":", 1)[1] if ":" in label and label.rsplit(":", 1)[1] else label


def split_points(parameters: dict, raw: list[str]) -> tuple[list[int], dict[int, str]]:
    """Which points are markers and which are model outputs.

    Parameters
    ----------
    parameters : dict
        The file's parameters, ``{"GROUP": {"NAME": [values]}}``.
    raw : list of str
        Every point's label as stored (:func:`raw_point_labels`).

    Returns
    -------
    markers : list of int
        Point columns that are marker positions, in file order.
    outputs : dict
        Point column -> kind (``"angle"``, ``"force"``, ...) of every model output, matched by the name
        after the subject prefix, so ``Sub:LKneeAngles`` in POINT:LABELS matches ``LKneeAngles`` in
        POINT:ANGLES and the other way round.
    """
    point = parameters.get("POINT", {})
    kinds: dict[str, str] = {}
    for group, kind in MODEL_OUTPUT_GROUPS.items():
        for label in point.get(group, []) or []:
            name = _short(str(label).strip())
            if name:
                kinds.setdefault(name, kind)
    outputs = {i: kinds[_short(label)] for i, label in enumerate(raw) if label and _short(label) in kinds}
    return [i for i in range(len(raw)) if i not in outputs], outputs


def raw_point_labels(parameters: dict, n_points: int) -> list[str]:
    """POINT:LABELS, LABELS2, ... joined and cut or padded to ``n_points`` entries."""
    point = parameters.get("POINT", {})
    labels = list(point.get("LABELS", []))
    extra = 2
    while f"LABELS{extra}" in point:
        labels.extend(point[f"LABELS{extra}"])
        extra += 1
    labels = [str(label).strip() for label in labels[:n_points]]
    return labels + [""] * (n_points - len(labels))


def clean_labels(raw: list[str]) -> tuple[str, ...]:
    """Marker names without subject prefixes, unique.

    * an empty label becomes ``*<index>`` (Vicon's name for unlabelled points);
    * ``Prefix:NAME`` becomes ``NAME``, unless two labels would then share a
      name: those keep their full label;
    * labels that are still repeated get ``#2``, ``#3``... so every column can
      be addressed by name.
    """
    full = [label if label else f"*{i}" for i, label in enumerate(raw)]
    short = [label.rsplit(":", 1)[1] if ":" in label and label.rsplit(":", 1)[1] else label for label in full]
    short_counts = Counter(short)
    chosen = [s if short_counts[s] == 1 else f for s, f in zip(short, full)]
    seen: Counter = Counter()
    totals = Counter(chosen)
    unique = []
    for label in chosen:
        seen[label] += 1
        unique.append(label if totals[label] == 1 or seen[label] == 1 else f"{label}#{seen[label]}")
    return tuple(unique)


def subjects(parameters: dict, raw: list[str]) -> tuple[str, ...]:
    """Subject names: SUBJECTS:NAMES, else the label prefixes in order of appearance."""
    names = [str(n).strip() for n in parameters.get("SUBJECTS", {}).get("NAMES", []) if str(n).strip()]
    if names:
        return tuple(dict.fromkeys(names))
    prefixes = [label.rsplit(":", 1)[0].strip() for label in raw if ":" in label]
    return tuple(dict.fromkeys(p for p in prefixes if p))


def normalise_units(values) -> str | None:
    """The POINT:UNITS value as ``"mm"``, ``"cm"`` or ``"m"``; None when absent or unknown."""
    for value in values or []:
        text = str(value).strip().lower()
        if text:
            return _UNIT_ALIASES.get(text)
    return None


def declared_units(values) -> str:
    """The first non-empty POINT:UNITS string as written in the file ('' if none)."""
    return next((str(v).strip() for v in values or [] if str(v).strip()), "")
