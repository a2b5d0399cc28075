"""Knowledge bases for motion reconstruction: built from ASF/AMC files, stored as one ``.npz``.

:func:`knowledge_base_of_files` reads skeleton motions with the project's AMC
reader and builds the knowledge base
(:func:`app.core.reconstruction.knowledge_base.build_knowledge_base`);
:func:`save_knowledge_base` / :func:`load_knowledge_base` store it atomically
(unique temporary file, fsync, rename: :mod:`app.io.atomic`).
:func:`cached_knowledge_base` keeps one per set of input files (names, sizes,
modification times, rate and :data:`FORMAT`), so an evaluation run does not
read the 287 HDM05 cuts again.
"""

from __future__ import annotations

import hashlib
from dataclasses import fields
from pathlib import Path
from typing import Sequence

import numpy as np

from app.core.reconstruction.knowledge_base import KnowledgeBase, build_knowledge_base
from app.core.skeleton import SkeletonMotion
from app.io.atomic import write_npz_atomic
from app.io.errors import MotionFileError
from app.io.loader import load_motion

FORMAT = 1
"""Bumped whenever what a stored knowledge base holds changes meaning."""

_TUPLES = ("sensor_names", "bone_names", "motion_names", "motion_labels", "motion_actors")


def knowledge_base_of_files(paths: Sequence[Path], rate: float = 100.0, placements=None,
                            progress=None) -> KnowledgeBase:
    """The knowledge base of AMC files (labels and actors from HDM05/CMU names or folders).

    Raises
    ------
    MotionFileError
        No file, a file that is not a skeleton motion, or unreadable files (named).
    """
    from app.io.library.labels import parse_labels
    from app.io.placements import builtin_placements

    paths = [Path(p) for p in paths]
    if not paths:
        raise MotionFileError("the library", "holds no skeleton motions (ASF/AMC) to build a knowledge base from")
    motions = []
    for path in paths:
        motion = load_motion(path)
        if not isinstance(motion, SkeletonMotion):
            raise MotionFileError(path, "is not a skeleton motion (ASF/AMC); the knowledge base needs poses")
        motions.append(motion)
    labels = [parse_labels(p) for p in paths]
    try:
        return build_knowledge_base(motions, placements or builtin_placements("bones"), rate,
                                    labels=[lab.label for lab in labels], actors=[lab.actor for lab in labels],
                                    progress=progress)
    except ValueError as exc:
        raise MotionFileError(paths[0].parent, str(exc)) from None


def save_knowledge_base(kb: KnowledgeBase, path: Path) -> Path:
    """Write ``kb`` to ``path`` (``.npz``) atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for f in fields(kb):
        value = getattr(kb, f.name)
        if f.name == "bone_dofs":
            arrays[f.name] = np.array([" ".join(d) for d in value])
        elif f.name in _TUPLES:
            arrays[f.name] = np.array(value)
        else:
            arrays[f.name] = np.asarray(value)
    arrays["format"] = np.array(FORMAT)
    return write_npz_atomic(path, arrays)


def load_knowledge_base(path: Path) -> KnowledgeBase:
    """Read a knowledge base written by :func:`save_knowledge_base` (MotionFileError if it is not one)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z.files or int(z["format"]) != FORMAT:
                raise MotionFileError(path, f"is not a knowledge base of format {FORMAT}; rebuild it")
            values = {}
            for f in fields(KnowledgeBase):
                raw = z[f.name]
                if f.name == "bone_dofs":
                    values[f.name] = tuple(tuple(s.split()) for s in raw.tolist())
                elif f.name in _TUPLES:
                    values[f.name] = tuple(str(s) for s in raw.tolist())
                elif f.name == "rate":
                    values[f.name] = float(raw)
                else:
                    values[f.name] = raw
    except (OSError, ValueError, KeyError) as exc:
        raise MotionFileError(path, f"cannot be read as a knowledge base ({exc})") from None
    return KnowledgeBase(**values)


def files_key(paths: Sequence[Path], rate: float) -> str:
    """A digest of the input files' names, sizes and modification times, the rate and :data:`FORMAT`."""
    stats = [(Path(p).name, Path(p).stat().st_size, int(Path(p).stat().st_mtime)) for p in paths]
    return hashlib.sha256(repr((FORMAT, float(rate), stats)).encode()).hexdigest()[:20]


def cached_knowledge_base(paths: Sequence[Path], cache: Path, rate: float = 100.0, progress=None,
                          placements=None) -> KnowledgeBase:
    """:func:`knowledge_base_of_files`, kept in ``cache`` under :func:`files_key`.

    ``placements`` (a PlacementSet; default the built-in HDM05 bones) is part of the key: the same motions
    with units at other places are another knowledge base.
    """
    key = files_key(paths, rate)
    if placements is not None:  # the default keeps the key it always had (existing caches stay valid)
        key = hashlib.sha256(repr((key, placements.name, [repr(s) for s in placements.sensors])).encode()
                             ).hexdigest()[:20]
    path = Path(cache) / f"reconstruction-kb-{key}.npz"
    if path.exists():
        return load_knowledge_base(path)
    kb = knowledge_base_of_files(paths, rate, placements=placements, progress=progress)
    save_knowledge_base(kb, path)
    return kb
