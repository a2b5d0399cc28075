"""The HDM05 41-marker suit on the synthetic performer.

Every marker is rigidly attached to one segment.  Offsets are in the segment
frame (see :mod:`app.core.demo.body`): ``x`` and ``y`` in metres for body_scale 1
(scaled with the body), the coordinate along the segment's main axis as a
fraction of the segment length, so markers follow the performer's proportions.

The markers that define the five virtual sensors are placed so that the
placement rule of ``resources/placements/hdm05_markers.toml`` gives exactly the
segment-fixed sensor frames of :mod:`app.core.demo.sensors`: LELB sits on the
forearm's long axis at the elbow and LWRA/LWRB symmetric about that axis at
the wrist (thumb side forward in the neutral pose); LKNE and LANK on the shank
axis at the knee and ankle, LSHN in front of the shank axis; the four waist
markers symmetric left/right and at one height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.core.demo.body import BodyModel, SegmentPoses

# label: (segment, x, y, fraction of segment length along its axis).  Right-side
# markers mirror the left ones (y -> -y) unless listed explicitly.
_LEFT_AND_CENTRE = {
    "LFHD": ("head", 0.09, 0.06, 0.68), "LBHD": ("head", -0.08, 0.06, 0.60),
    "C7": ("thorax", -0.08, 0.0, 0.98), "T10": ("thorax", -0.11, 0.0, 0.45),
    "CLAV": ("thorax", 0.06, 0.0, 0.86), "STRN": ("thorax", 0.11, 0.0, 0.55),
    "RBAC": ("thorax", -0.10, -0.09, 0.68),
    "LSHO": ("thorax", -0.01, 0.20, 0.95),
    "LUPA": ("left_upper_arm", -0.02, 0.05, -0.55),
    "LELB": ("left_lower_arm", 0.0, 0.0, 0.0),
    "LFRM": ("left_lower_arm", -0.01, 0.035, -0.55),
    "LWRA": ("left_lower_arm", 0.03, 0.0, -1.0),
    "LWRB": ("left_lower_arm", -0.03, 0.0, -1.0),
    "LFIN": ("left_hand", 0.0, 0.02, -0.45),
    "LFWT": ("pelvis", 0.10, 0.11, 0.9), "LBWT": ("pelvis", -0.08, 0.07, 0.9),
    "LTHI": ("left_thigh", 0.0, 0.08, -0.5),
    "LKNE": ("left_shank", 0.0, 0.0, 0.0),
    "LSHN": ("left_shank", 0.05, 0.0, -0.45),
    "LANK": ("left_shank", 0.0, 0.0, -1.0),
    "LHEE": ("left_foot", -0.07, 0.0, -0.4),
    "LTOE": ("left_foot", 0.15, 0.0, -0.75),
    "LMT5": ("left_foot", 0.10, 0.045, -0.85),
}


def _mirrored(label: str, spec):
    segment, x, y, axial = spec
    return "R" + label[1:], (segment.replace("left_", "right_"), x, -y, axial)


_MARKERS = dict(_LEFT_AND_CENTRE)
_MARKERS.update(_mirrored(k, v) for k, v in _LEFT_AND_CENTRE.items() if k.startswith("L"))


# The HDM05 / CMU 41-marker layout in its documented order; resources/markersets/hdm05_41.toml lists the
# same labels for readers and views, and tests/core/test_demo.py checks that the two agree.
HDM05_LABELS = (
    "LFHD", "RFHD", "LBHD", "RBHD", "C7", "T10", "CLAV", "STRN", "RBAC",
    "LSHO", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN",
    "RSHO", "RUPA", "RELB", "RFRM", "RWRA", "RWRB", "RFIN",
    "LFWT", "RFWT", "LBWT", "RBWT",
    "LTHI", "LKNE", "LSHN", "LANK", "LHEE", "LTOE", "LMT5",
    "RTHI", "RKNE", "RSHN", "RANK", "RHEE", "RTOE", "RMT5",
)


def hdm05_labels() -> tuple[str, ...]:
    """The 41 marker labels of the HDM05 layout, in file order."""
    return HDM05_LABELS


@dataclass(frozen=True, eq=False)
class MarkerLayout:
    """Where each marker sits on the body.

    Attributes
    ----------
    labels : tuple of str
        M labels in HDM05 order.
    segments : (M,) int
        Segment index each marker is attached to.
    local : (M, 3) float
        Marker position in its segment's frame, metres.
    """

    labels: tuple[str, ...]
    segments: np.ndarray
    local: np.ndarray


def marker_layout(body: BodyModel) -> MarkerLayout:
    """The 41-marker suit fitted to ``body``."""
    labels = hdm05_labels()
    missing = [label for label in labels if label not in _MARKERS]
    if missing:
        raise ValueError(f"the demo performer has no place for markers {missing}")
    segments, local = [], []
    for label in labels:
        segment, x, y, axial = _MARKERS[label]
        index = body.index(segment)
        segments.append(index)
        local.append((x * body.scale, y * body.scale, axial * body.lengths[index]))
    return MarkerLayout(labels, np.array(segments), np.array(local, dtype=float))


def marker_positions(poses: SegmentPoses, layout: MarkerLayout) -> np.ndarray:
    """(N, M, 3) global marker positions in metres for segment ``poses``."""
    rot = poses.rotations[:, layout.segments]  # (N, M, 3, 3)
    origin = poses.origins[:, layout.segments]  # (N, M, 3)
    return origin + np.einsum("nmij,mj->nmi", rot, layout.local)
