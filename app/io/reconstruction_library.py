"""A motion library folder as the reconstruction's knowledge base, cached beside it; recordings as its input.

:func:`library_knowledge_base` is what ``xmodal reconstruct --library`` and the
window's "Reconstruction library" use: the skeleton motions (ASF/AMC) of a
folder (:func:`library_motions`), their knowledge base
(:func:`app.io.reconstruction_store.knowledge_base_of_files`) kept in
``LIB/.xmodal/reconstruction-kb-<key>.npz``, written atomically.  The key
digests every AMC's and ASF's relative path, size and modification time, the
rate and the store's format, so an added, removed or edited file means a new
build (older builds in that folder are then removed).  The no-similar-motion threshold is calibrated
when the knowledge base is built and stored beside it
(:mod:`app.io.reconstruction_calibration`), so opening it does not calibrate again.  A library folder that
cannot be written (a read-only share) keeps its cache under the user cache
folder instead, one subfolder per library path.

:func:`recording_units` reads what the reconstruction is given: a real
recording (Xsens exports, a trial folder, a raw ``.xbus`` log) as measured, a
motion file (AMC, C3D) through its virtual sensors, resampled to the
knowledge base's rate.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.inertial import InertialRecording
from app.core.reconstruction import KnowledgeBase
from app.io.acclaim.amc import find_skeleton
from app.io.errors import MotionFileError
from app.io.reconstruction_calibration import calibrated_reconstructor, remove_stale
from app.io.reconstruction_store import FORMAT, knowledge_base_of_files, load_knowledge_base, save_knowledge_base

CACHE_FOLDER = ".xmodal"
PREFIX = "reconstruction-kb-"


def library_motions(folder: str | Path) -> list[tuple[Path, Path]]:
    """(AMC, its ASF) of every skeleton motion under ``folder``, sorted by path.

    Raises
    ------
    MotionFileError
        ``folder`` is missing, or holds no AMC whose ASF is found (the message
        says what it holds instead).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise MotionFileError(folder, "is not a folder; --library takes a folder of skeleton motions (ASF/AMC)")
    pairs, orphans = [], []
    for amc in sorted(p for p in folder.rglob("*") if p.suffix.lower() == ".amc" and CACHE_FOLDER not in p.parts):
        try:
            pairs.append((amc, find_skeleton(amc)))
        except MotionFileError:
            orphans.append(amc)
    if not pairs:
        others = sorted({p.suffix.lower() or p.name for p in folder.rglob("*") if p.is_file()})[:6]
        what = (f"{len(orphans)} AMC file(s) without their ASF skeleton" if orphans
                else f"only {', '.join(others)} files" if others else "no files")
        raise MotionFileError(folder, f"holds no skeleton motions (ASF/AMC) to reconstruct from ({what}); the "
                                      "knowledge base needs poses, e.g. the HDM05 cut_amc folder with its asf/")
    return pairs


def library_key(folder: Path, pairs, rate: float) -> str:
    """Digest of the library's files (relative paths, sizes, modification times), the rate and :data:`FORMAT`."""
    files = sorted({p for pair in pairs for p in pair})
    stats = []
    for path in files:
        stat = path.stat()
        try:
            name = str(path.relative_to(folder))
        except ValueError:  # an ASF found in an asf/ folder above the library
            name = str(path.resolve())
        stats.append((name, stat.st_size, stat.st_mtime_ns))
    return hashlib.sha256(repr((FORMAT, float(rate), stats)).encode()).hexdigest()[:20]


def cache_folder(folder: Path) -> Path:
    """``LIB/.xmodal`` when it can be written, else a folder of this library under the user cache."""
    beside = folder / CACHE_FOLDER
    if os.access(beside if beside.is_dir() else folder, os.W_OK):
        return beside
    from app.paths import cache_root
    digest = hashlib.sha256(str(folder.resolve()).encode()).hexdigest()[:16]
    return cache_root() / "reconstruction" / f"{folder.name}-{digest}"


def library_knowledge_base(folder: str | Path, rate: float = 100.0, progress=None) -> tuple[KnowledgeBase, Path]:
    """The knowledge base of ``folder``'s skeleton motions at ``rate`` Hz, and its cache file.

    Built when the library changed since the cached one (``progress(done, total, what)`` per motion read).
    """
    folder = Path(folder)
    pairs = library_motions(folder)
    store = cache_folder(folder)
    path = store / f"{PREFIX}{library_key(folder, pairs, rate)}.npz"
    if path.is_file():
        try:
            return load_knowledge_base(path), path
        except MotionFileError:
            pass  # damaged or of an older format: build it again
    kb = knowledge_base_of_files([amc for amc, _ in pairs], rate, progress=progress)
    save_knowledge_base(kb, path)
    calibrated_reconstructor(kb, path)  # the no-similar-motion threshold, stored now instead of on every open
    for old in store.glob(f"{PREFIX}*.npz"):
        if old != path:
            old.unlink(missing_ok=True)
    remove_stale(store, path.stem, PREFIX)
    return kb, path


def library_skeleton(folder: str | Path):
    """The ASF skeleton of the library's first motion (the default body a reconstruction is put on)."""
    from app.io.acclaim.asf import read_asf
    return read_asf(library_motions(folder)[0][1])


@dataclass(frozen=True)
class RecordingUnits:
    """What a recording gives the reconstruction: ``names`` (S,), (T, S, 3) ``acc`` m/s², (T, S, 4) ``quat``."""

    source: str
    names: tuple[str, ...]
    acc: np.ndarray
    quat: np.ndarray
    rate: float
    kind: str


def recording_of(path: str | Path, rate: float, mapping: dict | None = None,
                 skeleton: str | Path | None = None) -> tuple[InertialRecording, str]:
    """The recording's units as an :class:`InertialRecording` at ``rate`` Hz, and what kind of input it was.

    What the reconstruction reads and what the window draws over a reconstruction's result.

    Raises
    ------
    MotionFileError
        Unreadable or unsupported file (from the readers).
    """
    from app.io.loader import load_motion, sensors_of

    path = Path(path)
    if path.suffix.lower() == ".xbus" or (path.is_dir() and any(path.glob("*.xbus"))):
        from app.io.mtx.replay import log_path_of, replay_log
        result = replay_log(log_path_of(path), mapping)
        if result.recording is None:
            raise MotionFileError(path, "the raw log holds no complete sample")
        recording, kind = result.recording, "raw MTx log"
    else:
        motion = load_motion(path, skeleton=skeleton, mapping=mapping)
        recording = sensors_of(motion)
        kind = "inertial recording" if isinstance(motion, InertialRecording) else "virtual sensors of a motion file"
    if abs(recording.rate - rate) > 1e-9 * rate:
        recording = recording.resample(rate)
    return recording, kind


def recording_units(path: str | Path, rate: float, mapping: dict | None = None,
                    skeleton: str | Path | None = None) -> RecordingUnits:
    """The units of a recording at ``rate`` Hz as arrays (:func:`recording_of`)."""
    recording, kind = recording_of(path, rate, mapping, skeleton)
    acc = np.stack([s.acc for s in recording.sensors], axis=1)
    quat = np.stack([s.quat for s in recording.sensors], axis=1)
    return RecordingUnits(str(path), recording.names, acc, quat, float(rate), kind)
