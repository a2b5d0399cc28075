"""Write the synthetic demo take to disk (and keep a cached copy for the app).

Files of a demo folder:

* ``demo.c3d`` -- the performer's 41 HDM05 markers at 120 Hz (ezc3d),
* ``xsens/demo-<place>.txt`` -- one MT Manager text export per simulated MTx
  (100 Hz, noise model of :mod:`app.core.demo.noise`), readable as one trial,
* ``truth.npz`` -- noise-free sensor orientations, positions, accelerations and
  rates of turn at the mocap rate, per sensor (``<place>/quat`` ...),
* ``segments.csv`` -- the motion class of each clip with its times in seconds.

:func:`ensure_demo_data` keeps one copy per generator version in the user cache,
written to a temporary folder and renamed into place, so a half-written demo is
never picked up.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import app
from app.core.demo import generate_demo
from app.io.c3d.file import write_c3d
from app.io.xsens.writer import write_mtmanager
from app.paths import cache_dir


@dataclass(frozen=True)
class DemoPaths:
    """Where the files of one demo folder are."""

    folder: Path

    @property
    def c3d(self) -> Path:
        return self.folder / "demo.c3d"

    @property
    def xsens(self) -> Path:
        return self.folder / "xsens"

    @property
    def truth(self) -> Path:
        return self.folder / "truth.npz"

    @property
    def segments(self) -> Path:
        return self.folder / "segments.csv"

    def complete(self) -> bool:
        return self.c3d.is_file() and self.truth.is_file() and self.segments.is_file() and self.xsens.is_dir()


def write_demo(folder: str | Path, seed: int = 0) -> DemoPaths:
    """Generate the demo take with ``seed`` and write its files into ``folder``."""
    paths = DemoPaths(Path(folder))
    paths.folder.mkdir(parents=True, exist_ok=True)
    take = generate_demo(seed)
    write_c3d(take.markers, paths.c3d)
    paths.xsens.mkdir(exist_ok=True)
    write_mtmanager(take.inertial, paths.xsens, stem="demo")
    truth = {}
    for track in take.truth_mocap_rate.sensors:
        for field in ("quat", "position", "acc", "global_acc", "gyr"):
            truth[f"{track.name}/{field}"] = getattr(track, field)
    truth["rate"] = np.array(take.truth_mocap_rate.rate)
    np.savez_compressed(paths.truth, **truth)
    with open(paths.segments, "w", encoding="utf-8") as handle:
        handle.write("label,start_s,stop_s,active_start_s,active_stop_s\n")
        for seg in take.segments:
            handle.write(f"{seg.label},{seg.start_s:.4f},{seg.stop_s:.4f},"
                         f"{seg.active_start_s:.4f},{seg.active_stop_s:.4f}\n")
    return paths


def generator_version() -> str:
    """Changes whenever the generator's code (or xmodal's version) changes."""
    digest = hashlib.sha256(app.__version__.encode())
    demo_dir = Path(app.__file__).parent / "core" / "demo"
    for source in sorted(demo_dir.glob("*.py")):  # absent in a frozen build: the version alone counts
        digest.update(source.read_bytes())
    return digest.hexdigest()[:12]


def ensure_demo_data() -> DemoPaths:
    """The cached demo folder, generated on first use (about a second)."""
    paths = DemoPaths(cache_dir() / f"demo-{generator_version()}")
    if paths.complete():
        return paths
    staging = Path(tempfile.mkdtemp(prefix=".demo-", dir=cache_dir()))
    try:
        write_demo(staging)
        try:
            os.replace(staging, paths.folder)
        except OSError:  # another process won the race, or an old partial copy is in the way
            if not paths.complete():
                shutil.rmtree(paths.folder, ignore_errors=True)
                os.replace(staging, paths.folder)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return paths


def write_class_clips(root: str | Path, classes, takes: int | None = None, first: int = 0,
                      duration: float = 8.0) -> list[Path]:
    """Demo clips as a class-per-folder C3D tree under ``root``, the layout ``xmodal index`` reads.

    Clip ``number`` (counting from ``first``, one per entry of ``classes``, which may repeat a class) is
    ``<root>/<class>/HDM_bd_<class>_<number:03d>[_<take>]_120.c3d`` with seed ``number + 100 take``
    (HDM05's file-name pattern, so the performer and class are read from the name); ``takes`` None: one
    clip per entry and no take in the name.  ``duration`` in seconds.  Returns the paths written.
    """
    from app.core.demo import generate_clip

    paths = []
    for number, motion_class in enumerate(classes, first):
        for take in range(1 if takes is None else takes):
            suffix = "" if takes is None else f"_{take}"
            path = Path(root) / motion_class / f"HDM_bd_{motion_class}_{number:03d}{suffix}_120.c3d"
            path.parent.mkdir(parents=True, exist_ok=True)
            write_c3d(generate_clip(motion_class, seed=number + 100 * take, duration=duration).markers, path)
            paths.append(path)
    return paths
