"""Open any supported motion file by what it is, and get its (virtual) sensors.

Every command and the desktop window open files through :func:`load_motion`,
so all of them accept the same formats and give the same messages:

==========================  =====================================================
C3D (``.c3d``)              :class:`~app.core.motion.MarkerMotion` (ezc3d)
AMC (``.amc``)              :class:`~app.core.skeleton.SkeletonMotion`; its ASF is
                            found beside it / in an ``asf/`` folder, or given
MT Manager export, DOT CSV  :class:`~app.core.inertial.InertialRecording`
MVNX (``.mvnx``)            :class:`~app.core.inertial.InertialRecording`
a folder of Xsens exports   one multi-sensor :class:`InertialRecording`
==========================  =====================================================
"""

from __future__ import annotations

from pathlib import Path

from app.core.inertial import InertialRecording
from app.core.motion import MarkerMotion
from app.core.placements import PlacementSet
from app.core.skeleton import SkeletonMotion
from app.core.virtual_sensors import virtual_sensors
from app.io.errors import MotionFileError, check_regular_file

Motion = MarkerMotion | SkeletonMotion | InertialRecording

SUPPORTED = "C3D, ASF/AMC, Xsens MT Manager text exports, Xsens DOT CSV or MVNX"


def load_motion(path: str | Path, *, skeleton: str | Path | None = None, rate: float | None = None,
                mapping: dict[str, str] | None = None) -> Motion:
    """Read ``path`` into the matching motion object.

    Parameters
    ----------
    path : str or Path
        A file, or a folder holding the per-sensor exports of one Xsens trial.
    skeleton : path, optional
        ASF skeleton for an AMC file (default: found by the HDM05/CMU naming).
    rate : float, optional
        Sampling rate in Hz for files that do not state one.
    mapping : dict, optional
        Xsens device id → body place (see :func:`app.io.xsens.trial.load_device_mapping`).

    Raises
    ------
    MotionFileError
        Naming the file and the problem (missing, unreadable, unsupported, broken).
    """
    path = Path(path)
    if not path.exists():
        raise MotionFileError(path, "no such file or folder")
    if rate is not None and not 0 < rate < float("inf"):
        raise MotionFileError(path, f"the rate given for it ({rate:g} Hz) is not a positive number")
    if path.is_dir():
        from app.io.xsens.trial import read_xsens_trial
        return read_xsens_trial(path, mapping, rate=rate)
    check_regular_file(path, "a motion file")  # before anything opens it: a FIFO would block
    if skeleton is not None:
        check_regular_file(skeleton, "an ASF skeleton file")
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        from app.io.c3d.file import read_c3d
        return read_c3d(path)
    if suffix == ".amc":
        from app.io.acclaim.amc import load_amc
        return load_amc(path, skeleton, rate=rate)
    if suffix == ".asf":
        raise MotionFileError(path, "an ASF file holds a skeleton but no motion; open one of its AMC files "
                                    "(the skeleton is found beside it or in an asf/ folder, or give --skeleton)")
    from app.io.xsens.detect import detect_xsens_format
    kind = detect_xsens_format(path)
    if kind == "mtmanager":
        from app.io.xsens.mtmanager import read_mtmanager
        recording = read_mtmanager(path, rate=rate)
    elif kind == "xsens_dot":
        from app.io.xsens.dot import read_xsens_dot
        recording = read_xsens_dot(path, rate=rate)
    elif kind == "mvnx":
        from app.io.xsens.mvnx import read_mvnx
        recording = read_mvnx(path)
    else:
        raise MotionFileError(path, f"not a motion file xmodal can read (expected {SUPPORTED})")
    return recording.renamed(mapping) if mapping else recording


def sensors_of(motion: Motion, placements: PlacementSet | None = None) -> InertialRecording:
    """The inertial view of any motion: a real recording as it is, mocap
    through its virtual sensors.

    Without ``placements`` a marker motion gets the first built-in marker set
    its labels fit (HDM05 41 markers, Vicon segments, Plug-in Gait; see
    :mod:`app.io.placement_choice`) and a skeleton motion the HDM05 bones.

    Raises
    ------
    MotionFileError
        When no placement set fits the markers, naming what each set needs.
    """
    if isinstance(motion, InertialRecording):
        return motion
    if isinstance(motion, MarkerMotion):
        from app.io.placement_choice import choose_placements, needs_message
        if placements is None:
            placements = choose_placements(motion.labels)
            if placements is None:
                raise MotionFileError(motion.provenance.source, needs_message(motion.labels))
        elif placements.missing_markers(motion.labels):
            raise MotionFileError(motion.provenance.source, needs_message(motion.labels, [placements]))
        placements = placements.for_labels(motion.labels)
    elif placements is None:
        from app.io.placements import builtin_placements
        placements = builtin_placements("bones")
    try:
        return virtual_sensors(motion, placements)
    except KeyError as exc:
        raise MotionFileError(motion.provenance.source,
                              f"cannot place the virtual sensors of {placements.name!r}: {exc.args[0]}") from None
    except ValueError as exc:  # bone placements for markers or the other way round
        raise MotionFileError(motion.provenance.source, str(exc)) from None


def describe_kind(motion: Motion) -> str:
    """A short human name for the kind of motion."""
    if isinstance(motion, MarkerMotion):
        return "marker motion"
    if isinstance(motion, SkeletonMotion):
        return "skeleton motion"
    return "inertial recording"
