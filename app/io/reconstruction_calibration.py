"""The reconstruction's no-similar-motion threshold, calibrated once and stored with the knowledge base.

:class:`~app.core.reconstruction.Reconstructor` calibrates its threshold on the
knowledge base when its settings give none
(:func:`~app.core.reconstruction.settings.calibrate_threshold`: 1,000 searches of
64 neighbours).  That was done on every start of a live reconstruction and of
``xmodal reconstruct``: a few tenths of a second with the HNSW index, 10-30 s
with scipy's exact kd-tree (the fallback without hnswlib, and the frozen build)
on the 2-core build machine under load.  The threshold only depends on the
knowledge base and on the settings that shape the search space, so it is
computed when the knowledge base is built (or the first time a stored one is
opened without it) and kept beside it as ``<knowledge base>-threshold-<key>.json``,
written atomically (:mod:`app.io.atomic`); ``<key>`` digests those settings and
the index kind, so other settings never read a threshold calibrated for others.
"""

from __future__ import annotations

import hashlib
import inspect
import json
from dataclasses import replace
from pathlib import Path

from app.core.reconstruction import Reconstructor
from app.core.reconstruction.index import hnsw_available
from app.core.reconstruction.settings import ReconstructionSettings, calibrate_threshold
from app.io.atomic import write_text_atomic

SUFFIX = "-threshold-"
VERSION = 1
"""Bumped when what the threshold means changes in a way the key does not see (the calibration's code)."""


def calibration_key(settings: ReconstructionSettings) -> str:
    """Digest of what the threshold depends on: the units, features, weights, axes, the index kind used and the
    calibration's parameters."""
    kind = settings.index_kind
    if kind == "auto":
        kind = "hnsw" if hnsw_available() else "kdtree"
    # the calibration's own parameters too (quantile, factor, samples): a changed calibration is a new key
    shape = (VERSION, tuple(settings.sensors), settings.acceleration_only, tuple(settings.lags),
             settings.orientation_weight, settings.acceleration_weight, settings.dims, kind,
             str(inspect.signature(calibrate_threshold)))
    return hashlib.sha256(repr(shape).encode()).hexdigest()[:16]


def calibration_path(kb_path: Path, settings: ReconstructionSettings) -> Path:
    """Where the threshold of ``settings`` for the knowledge base at ``kb_path`` is kept."""
    kb_path = Path(kb_path)
    return kb_path.with_name(f"{kb_path.stem}{SUFFIX}{calibration_key(settings)}.json")


def stored_threshold(kb_path: Path, settings: ReconstructionSettings) -> float | None:
    """The stored threshold, or None (none stored, or a file that is not one: calibrated again)."""
    try:
        value = json.loads(calibration_path(kb_path, settings).read_text(encoding="utf-8"))["threshold"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return float(value) if isinstance(value, (int, float)) and value > 0 else None


def store_threshold(kb_path: Path, settings: ReconstructionSettings, threshold: float) -> Path:
    """Write the threshold beside the knowledge base atomically; returns the file."""
    path = calibration_path(kb_path, settings)
    text = json.dumps({"threshold": float(threshold), "knowledge_base": Path(kb_path).name,
                       "key": calibration_key(settings)}, indent=1)
    return write_text_atomic(path, text + "\n")


def calibrated_reconstructor(kb, kb_path: Path, settings: ReconstructionSettings | None = None,
                             skeleton=None, placements=None, joints: bool = True) -> Reconstructor:
    """A :class:`Reconstructor` of ``kb`` whose threshold is the stored one (calibrated and stored when missing).

    A threshold given in ``settings`` wins.  A folder that cannot be written only costs the calibration
    next time.  ``skeleton`` and ``placements`` (the units' places on it) turn the kinematic refinement on,
    as :class:`Reconstructor` says: the command and the window pass both, so they reconstruct alike;
    ``joints`` False: no joint positions per result (the window computes them for the poses it draws).
    """
    settings = settings or ReconstructionSettings(sensors=kb.sensor_names)
    if settings.threshold is not None:
        return Reconstructor(kb, settings, skeleton, placements=placements, joints=joints)
    threshold = stored_threshold(kb_path, settings)
    if threshold is not None:
        return Reconstructor(kb, replace(settings, threshold=threshold), skeleton, placements=placements,
                             joints=joints)
    reconstructor = Reconstructor(kb, settings, skeleton, placements=placements, joints=joints)
    try:
        store_threshold(kb_path, settings, reconstructor.threshold)
    except OSError:
        pass
    return reconstructor


def remove_stale(folder: Path, keep_stem: str, prefix: str) -> None:
    """Remove the thresholds of knowledge bases ``prefix*`` in ``folder`` other than ``keep_stem``'s."""
    for path in Path(folder).glob(f"{prefix}*{SUFFIX}*.json"):
        if not path.name.startswith(keep_stem + SUFFIX):
            path.unlink(missing_ok=True)
