"""Live reconstruction without Qt: a connected device's units turned into a full body, frame by frame.

:func:`prepare` (a :class:`~app.ui.workers.tasks.TaskRunner` worker) loads the
chosen library's knowledge base (built and cached beside the library when it
changed, :func:`app.io.reconstruction_library.library_knowledge_base`) and makes a
:class:`LiveReconstructor` for the device's body places and rate.
:func:`stream` is the long-running worker: it polls the session's
:class:`~app.io.mtx.buffer.SampleBuffer` (``snapshot``: thread-safe, removes
nothing), pushes every sample not seen yet through the causal
:class:`~app.core.reconstruction.Reconstructor` (one push per device frame,
so the graph and windows see the stream at the device rate) and leaves the
newest pose in :class:`ReconstructionState` (a lock-protected slot).  The
reconstructor itself runs in a child process
(:mod:`app.state.capture.reconstruction_process`): computed in a thread of
the window's process, its pure-Python steps held the GIL so often that the
GUI thread got it only every few hundred milliseconds (3.5 poses drawn per
second, event-loop stalls of 200 ms p99 on the 2-core build machine); the
worker thread now only moves samples and poses through a pipe, waiting
with the GIL released.  The GUI
takes it from there on its own timer and draws it; the worker never touches
Qt, the GUI thread never computes a pose.  Forward kinematics runs for the
newest frame of each batch only, and so do the blend and the refinement
(:meth:`~app.core.reconstruction.Reconstructor.advance` for the older ones):
frames the GUI would never draw cost only the search and the graph, so a
backlog is worked off at several times the device rate and the pose sent is
always the newest frame's.

A unit that stops giving data mid-take is held at its last values by the
reconstructor while the others go on; each pose names the units held
(``LivePose.held``), which the window's status line and read-out say.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.reconstruction import ReconstructionInputError, Reconstructor, SensorFrame
from app.core.reconstruction.pose import pose_positions, root_local_from_global
from app.state.observable import Observable

NO_LIBRARY = "Reconstruction ▸ Choose library…: a folder of ASF/AMC motions to reconstruct the body from"
NO_DEVICE = "connect a device (or the demo device) to see its body reconstructed"
NOT_SIMILAR = "no similar motion in the library"


@dataclass(frozen=True)
class LivePose:
    """One reconstructed frame, ready to draw.

    Attributes
    ----------
    joints : (B, 3) float
        Joint positions, metres; the root kept over the origin (travel removed) so the body stays in view.
    sensor_positions : (S, 3) float
        Where the units sit on the reconstructed body (their bones, at their placement).
    sensor_quats : (S, 4) float
        The measured orientations of the units (sensor -> global).
    confidence : float
        0..1, from how far the nearest neighbours are (1: as close as the library's own motions).
    similar : bool
        False: no similar motion in the library.
    counter : int
        The device sample counter of the frame.
    received : float
        ``time.monotonic()`` when that sample reached the buffer.
    computed : float
        ``time.monotonic()`` when the pose was ready.
    held : tuple of str
        Units without data in this frame (held at their last values).
    """

    joints: np.ndarray
    sensor_positions: np.ndarray
    sensor_quats: np.ndarray
    confidence: float
    similar: bool
    counter: int
    received: float
    computed: float
    held: tuple = ()


class ReconstructionState(Observable):
    """The chosen library, a status line and the newest pose.

    ``library`` and ``status`` change on the GUI thread (events ``library``,
    ``status``); :meth:`publish` is called by the worker and only fills the
    slot that :meth:`take` empties on the GUI thread.
    """

    def __init__(self, history: int = 600):
        super().__init__()
        self.library: str | None = None
        self.status = NO_LIBRARY
        self.edges: np.ndarray = np.zeros((0, 2), dtype=np.int64)
        self.sensor_names: tuple[str, ...] = ()
        self._lock = threading.Lock()
        self._newest: LivePose | None = None
        self.published = 0
        self.drawn: deque = deque(maxlen=history)  # the poses handed to the view, oldest first (tests)
        self.truth_mode = "beside"  # the true body, when a motion file drives the device: off, over, beside

    def set_library(self, folder: str | None) -> None:
        if folder != self.library:
            self.library = folder
            self.notify("library", folder)

    def set_truth_mode(self, mode: str) -> None:
        """How the true body is drawn: "off", "over" or "beside" the reconstruction (event ``truth_mode``)."""
        if mode not in ("off", "over", "beside"):
            raise ValueError(f"unknown true-body mode {mode!r}; use off, over or beside")
        if mode != self.truth_mode:
            self.truth_mode = mode
            self.notify("truth_mode", mode)

    def set_status(self, text: str) -> None:
        if text != self.status:
            self.status = text
            self.notify("status", text)

    def publish(self, pose: LivePose) -> None:
        """Worker: the newest pose (replaces one not taken yet)."""
        with self._lock:
            self._newest = pose
            self.published += 1

    def take(self) -> LivePose | None:
        """GUI: the newest pose since the last take, or None."""
        with self._lock:
            pose, self._newest = self._newest, None
        return pose

    def clear(self) -> None:
        with self._lock:
            self._newest = None
        self.drawn.clear()


class LiveReconstructor:
    """Device samples (bus order) to :class:`LivePose`, through a :class:`Reconstructor`.

    Parameters
    ----------
    reconstructor : Reconstructor
        With ``skeleton`` (its root then local to the ASF) or without; its ``joints`` off either way: FK is
        done here, for the drawn frames only.
    skeleton : Skeleton
        The body drawn (the library's first skeleton).
    places : dict of str to (bone index, along)
        Where each unit sits on the body (its placement).
    sensors : sequence of str
        The device's body places in bus order.
    device_rate : float
        Hz; must be the knowledge base's rate.

    Raises
    ------
    ReconstructionInputError
        The device lacks units of the knowledge base's sensor set, or runs at another rate.
    """

    def __init__(self, reconstructor: Reconstructor, skeleton, places: dict, sensors, device_rate: float):
        kb, needed = reconstructor.kb, reconstructor.settings.sensors
        sensors = tuple(sensors)
        missing = [n for n in needed if n not in sensors]
        if missing:
            raise ReconstructionInputError(
                f"the device has the units {', '.join(sensors) or 'none'}; the knowledge base's sensor set needs "
                f"{', '.join(needed)} (missing {', '.join(missing)}): set the body places in the capture panel")
        if abs(device_rate - kb.rate) > 1e-6 * kb.rate:
            raise ReconstructionInputError(f"the device runs at {device_rate:g} Hz, the knowledge base at "
                                           f"{kb.rate:g} Hz: set the device rate to {kb.rate:g} Hz")
        self.reconstructor, self.skeleton = reconstructor, skeleton
        self.names = tuple(needed)
        self.columns = [sensors.index(n) for n in needed]
        self.places = [places[n] for n in needed]
        self.rate = float(device_rate)
        self.last_counter: int | None = None
        self.lost: set[str] = set()  # units without data in the newest frame
        self.description = f"{len(kb.motion_names)} motions, {kb.n_frames} frames"

    def reset(self) -> None:
        self.reconstructor.reset()
        self.last_counter = None
        self.lost.clear()

    def feed(self, block) -> LivePose | None:
        """Push the samples of ``block`` (a SampleBlock) not fed yet; the newest pose (None: nothing new)."""
        keep = block.counter > self.last_counter if self.last_counter is not None else slice(None)
        counter, acc, quat = block.counter[keep], block.acc[keep], block.quat[keep]
        if not len(counter):
            return None
        received = block.received[keep]
        frames = [SensorFrame(self.names, acc[t][self.columns], quat[t][self.columns]) for t in range(len(counter))]
        for frame in frames[:-1]:  # queued frames nobody will see: graph and windows only, so it never lags
            self.reconstructor.advance(frame)
        result = self.reconstructor.push(frames[-1])
        self.last_counter = int(counter[-1])
        self.lost = set(result.held_units)
        return self._pose(result, quat[-1][self.columns], int(counter[-1]), float(received[-1]))

    def _pose(self, result, quats, counter: int, received: float) -> LivePose:
        sk = self.skeleton
        root = result.root_position.copy()
        root[:2] = 0.0  # travel is dead reckoning: drawn in place, the view follows nothing
        local = result.local.copy()
        if self.reconstructor.skeleton is None:  # with a skeleton the result's root is already the ASF's local one
            local[0] = root_local_from_global(sk, result.root_rotation[None])[0]
        joints = pose_positions(sk, root[None], local[None, 0], local[None])[0][0]
        parents = np.where(sk.parents < 0, 0, sk.parents)
        spots = np.array([joints[parents[b]] + along * (joints[b] - joints[parents[b]]) for b, along in self.places])
        return LivePose(joints, spots, np.array(quats, dtype=float), float(result.confidence), bool(result.similar),
                        counter, received, time.monotonic(), tuple(result.held_units))


def live_reconstructor(kb, folder: str, sensors, device_rate: float, kb_path=None) -> LiveReconstructor:
    """The :class:`LiveReconstructor` of knowledge base ``kb`` of ``folder`` for the device's places and rate.

    With ``kb_path`` (the stored knowledge base) its stored no-similar-motion threshold is used (calibrated and
    stored when missing, :func:`app.io.reconstruction_calibration.calibrated_reconstructor`).
    """
    from app.io.placements import builtin_placements
    from app.io.reconstruction_calibration import calibrated_reconstructor
    from app.io.reconstruction_library import library_skeleton

    skeleton = library_skeleton(folder)
    placements = builtin_placements("bones")
    places = {p.name: (skeleton.index(p.bone), float(p.along)) for p in placements.sensors}
    # the skeleton and the units' places: the kinematic refinement of `xmodal reconstruct` runs live too
    reconstructor = (calibrated_reconstructor(kb, kb_path, skeleton=skeleton, placements=placements, joints=False)
                     if kb_path is not None
                     else Reconstructor(kb, skeleton=skeleton, placements=placements, joints=False))
    live = LiveReconstructor(reconstructor, skeleton, places, sensors, device_rate)
    live.description = f"{Path(folder).name} ({len(kb.motion_names)} motions)"
    return live


def prepare(state, folder: str, sensors, device_rate: float):
    """Worker: the knowledge base of ``folder`` (built when needed, with progress), then its live
    reconstructor in a child process (:class:`~app.state.capture.reconstruction_process.ReconstructionProcess`)."""
    from app.io.reconstruction_library import library_knowledge_base
    from app.state.capture.reconstruction_process import ReconstructionProcess

    progress = getattr(state, "progress", None)
    _kb, path = library_knowledge_base(folder, rate=float(device_rate),
                                       progress=(lambda i, n, what: progress(i, n, f"knowledge base: {what}"))
                                       if progress else None)
    return ReconstructionProcess(path, folder, sensors, device_rate)


def stream(state, live: LiveReconstructor, buffer, model: ReconstructionState, poll_s: float = 0.002) -> int:
    """Worker: feed ``buffer`` into ``live`` until asked to stop; each batch's newest pose into ``model``.

    Returns the frames fed.  Units without data show in each pose's ``held``.  ``live`` (a
    :class:`LiveReconstructor` or its :class:`~app.state.capture.reconstruction_process.ReconstructionProcess`)
    is closed at the end.
    """
    fed = 0
    window = int(live.rate) + 1  # a second of samples: more than a GUI stall will leave unread
    try:
        wait = getattr(buffer, "wait_for", None)
        while not state.should_stop():
            arrived = buffer.stats.samples if wait is not None else 0
            block = buffer.snapshot(last=window)
            before = live.last_counter
            pose = live.feed(block) if block.n_samples else None
            if pose is None:
                # Sleep until the reader appends (woken by the buffer): polling every few ms took the GIL
                # from the GUI thread hundreds of times a second, each hand-over slow on a loaded machine.
                wait(arrived + 1, 0.05) if wait is not None else time.sleep(poll_s)
                continue
            fed += pose.counter - (before if before is not None else pose.counter - 1)
            model.publish(pose)
    finally:
        close = getattr(live, "close", None)
        if close is not None:
            close()
    return fed
