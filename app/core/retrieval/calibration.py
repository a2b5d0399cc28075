"""Real units in the library's sensor frames, from the gravity direction alone (functional levelling).

A unit strapped on in an arbitrary orientation (the Neura Sparse MTw units sit
68-173° away from any anatomical frame) cannot query a library of virtual
sensors whose axes follow the bones: v_ĝ and v_a depend on the axes.  Without a
mocap reference, the one anatomical direction a recording reveals by itself is
the mean up direction over a take of upright motion.  :func:`level_to_library`
rotates every unit by the smallest rotation that takes its mean ĝ onto the up
direction the library's sensor has when upright (:data:`HDM05_UPRIGHT_UP`).
The rotation about that direction stays unknown: pitch θ (angle of the limb
axis to the vertical) is right, roll φ only as far as the unit's own axes
happen to lie like the library's.  Reports say so.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from app.core.alignment import apply_mounting
from app.core.features.pitch_roll import gravity_direction
from app.core.inertial import InertialRecording

#: Up in the HDM05 bone-placement sensor frames when standing (resources/placements/hdm05_bones.toml):
#: the hip's x axis points up; forearm and shank x axes point along the bone, away from the body: down.
HDM05_UPRIGHT_UP = {"hip": (1.0, 0.0, 0.0), "left_lower_arm": (-1.0, 0.0, 0.0), "right_lower_arm": (-1.0, 0.0, 0.0),
                    "left_lower_leg": (-1.0, 0.0, 0.0), "right_lower_leg": (-1.0, 0.0, 0.0)}


def levelling_rotation(mean_up: np.ndarray, target_up) -> np.ndarray:
    """(4,) ``M`` with ``M[mean_up] ∥ target_up``, the smallest such rotation (``w, x, y, z``)."""
    rotation, _ = Rotation.align_vectors(np.atleast_2d(target_up), np.atleast_2d(mean_up))
    return rotation.as_quat(canonical=True, scalar_first=True)


def level_to_library(recording: InertialRecording, upright_up=HDM05_UPRIGHT_UP,
                     frames: slice | None = None) -> tuple[InertialRecording, dict]:
    """Every sensor named in ``upright_up`` levelled (the others unchanged).

    ``frames`` (default: all) are the frames whose mean up direction is used, e.g. the first
    seconds of standing still: what a live stream knows before the movement starts.

    Returns
    -------
    recording : InertialRecording
    rotations_deg : dict of str to float
        The angle each unit was turned by.
    """
    tracks, angles = [], {}
    for track in recording.sensors:
        if track.name not in upright_up or not track.has_orientation:
            tracks.append(track)
            continue
        up = gravity_direction(track.quat)[frames if frames is not None else slice(None)]
        if not np.isfinite(up).all(axis=1).any():
            raise ValueError(f"{track.name}: no orientation in the frames used for levelling")
        mean_up = np.nanmean(up[np.isfinite(up).all(axis=1)], axis=0)
        mounting = levelling_rotation(mean_up / np.linalg.norm(mean_up), upright_up[track.name])
        angles[track.name] = float(np.degrees(2 * np.arccos(min(1.0, abs(mounting[0])))))
        tracks.append(apply_mounting(track, mounting))
    return replace(recording, sensors=tuple(tracks)), angles


def level_running(recording: InertialRecording, upright_up=HDM05_UPRIGHT_UP) -> InertialRecording:
    """:func:`level_to_library` with a running estimate: frame t turned by the mean up of frames 0..t only.

    Causal (what a live stream knows at each frame), so a recording fed as a stream is levelled as it would be
    live; the turn settles as the take goes on (the first frames use the few seen so far).  Frames before the
    first with an orientation stay as mounted.
    """
    tracks = []
    for track in recording.sensors:
        if track.name not in upright_up or not track.has_orientation:
            tracks.append(track)
            continue
        up = gravity_direction(track.quat)  # (T, 3)
        ok = np.isfinite(up).all(axis=1)
        mean = np.cumsum(np.where(ok[:, None], up, 0.0), axis=0)
        seen = np.linalg.norm(mean, axis=1)
        mean = mean / np.where(seen > 0, seen, 1.0)[:, None]
        target = np.asarray(upright_up[track.name], dtype=np.float64)
        target = target / np.linalg.norm(target)
        axis = np.cross(mean, target)
        angle = np.arctan2(np.linalg.norm(axis, axis=1), mean @ target)
        norm = np.linalg.norm(axis, axis=1)
        axis = np.where(norm[:, None] > 1e-12, axis / np.where(norm > 1e-12, norm, 1.0)[:, None],
                        [1.0, 0.0, 0.0])  # parallel (angle 0) or opposite (angle pi: any perpendicular... x)
        rotvec = np.where((seen > 0)[:, None], axis * angle[:, None], 0.0)
        mounting = Rotation.from_rotvec(rotvec).as_quat(canonical=True, scalar_first=True)
        tracks.append(apply_mounting(track, mounting))
    return replace(recording, sensors=tuple(tracks))
