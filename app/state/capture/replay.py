"""A recording played as a live device: what the recogniser sees from real units, without the units.

:class:`ReplayDevice` serves the body-place units of a recording (an MT
Manager trial folder of real Xsens units, or any motion file) through the
project's Xbus Master simulator as a pyserial ``xmodalsim://`` URL, so the
host path is the one of a USB device: :func:`~app.state.capture.device.connect`
reads the device, sets the rate, starts measuring, the reader thread fills the
session's buffer, :func:`replay_step` (the replay's
:func:`~app.state.capture.recognition.recognize_step`) feeds the recogniser.  The simulator paces one sample per period against absolute
deadlines, so the recording plays in real time, or ``speed`` times faster when
the host sets ``speed`` times the recording's rate (sample ``k`` still belongs
at ``k / rate`` seconds of the recording: the recogniser is given the
recording's rate, not the device's).

A device may stream before the host has set it up (after power-up or the
Reset that applies a faster baud rate, when the host misses the WakeUp), so
the pass is started explicitly once the host measures: :meth:`ReplayDevice.start_pass`
switches the device to the recording's first sample (``VirtualDevice.perform``)
and returns that sample's counter in the session's buffer; :func:`replay_step`
feeds the ``n_frames`` samples from there and nothing of the simulator's next loop.
"""

from __future__ import annotations

import time
from pathlib import Path

from app.io.errors import MotionFileError
from app.io.mtx.errors import MtxTimeoutError
from app.io.xbus.constants import period_for_rate


class ReplayDevice:
    """The paper's body places of a recording, measured by a simulated Xbus Master (or one MTx).

    Parameters
    ----------
    path : file or folder
        A recording xmodal reads (see :func:`app.io.mtx.signals.recording_signals`).
    mapping : dict, optional
        Device id -> body place.
    level_s : float, optional
        Level the units by their mean gravity over the first ``level_s`` seconds (0: the whole take).
    speed : float
        Times real time; the device rate ``speed * rate`` must be a valid MTx rate (115200 Hz / integer).
    rate : float, optional
        Resample the recording to this rate first (a 120 Hz AMC replayed as a 100 Hz device; default: its own).

    Raises
    ------
    MotionFileError
        The recording cannot be read or replayed at that speed (naming the file).
    """

    def __init__(self, path, *, mapping=None, level_s: float | None = None, speed: float = 1.0, skeleton=None,
                 rate: float | None = None):
        from app.io.mtx.protocol_xmodalsim import serve
        from app.io.mtx.signals import recording_signals
        from app.io.mtx.simulator import VirtualDevice

        self.path = Path(path)
        if not speed > 0:
            raise MotionFileError(self.path, f"the replay speed must be positive, not {speed:g}")
        self.signals = recording_signals(path, mapping=mapping, level_s=level_s, skeleton=skeleton, rate=rate)
        self.truth = None  # the true body, when the recording is a skeleton motion (set by open_connection)
        self.rate, self.speed = self.signals.rate, float(speed)
        self.device_rate = self.rate * self.speed
        try:
            period_for_rate(self.device_rate)
        except ValueError as exc:
            raise MotionFileError(self.path, f"cannot be replayed at {speed:g}x its {self.rate:g} Hz: {exc}") from None
        self.device = VirtualDevice(self.signals, xbus_master=self.signals.n_sensors > 1)
        self.simulator = serve(self.device, power_on=False)  # no WakeUp window to miss at the start

    @property
    def n_frames(self) -> int:
        """Samples of one pass of the recording."""
        return self.signals.n_frames

    @property
    def duration_s(self) -> float:
        """Seconds of recording (one pass); it takes ``duration_s / speed`` to play."""
        return self.n_frames / self.rate

    @property
    def port(self) -> str:
        return self.simulator.port

    @property
    def places(self) -> tuple[str, ...]:
        """Body places of the units, in bus order."""
        return tuple(self.signals.names)

    def mapping(self) -> dict[str, str]:
        """The simulated units' device ids -> body places."""
        return self.device.mapping()

    def start_pass(self, buffer, timeout: float = 5.0) -> int:
        """Play the recording from its first sample now; returns that sample's (unwrapped) counter in ``buffer``.

        Raises
        ------
        MtxTimeoutError
            The measuring device did not take the recording within ``timeout`` seconds.
        """
        self.device.switched_at = None
        self.device.perform(self.signals)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            newest = buffer.snapshot(last=1)
            if self.device.switched_at is not None and newest.n_samples:
                last = int(newest.counter[-1])
                since = (last - self.device.switched_at) % (1 << 16)  # the device's counter is 16 bits
                if since < (1 << 15):  # the switched sample has reached the buffer
                    return last - since
            time.sleep(0.005)
        raise MtxTimeoutError(self.port, f"the replay of {self.path} did not start within {timeout:g} s")

    def stop(self) -> None:
        self.simulator.stop()


def replay_step(recognizer, buffer, first: int, n_frames: int):
    """Worker: :func:`~app.state.capture.recognition.recognize_step` for one pass of a replay.

    Feeds every sample of ``buffer`` not fed yet whose counter lies in ``first`` .. ``first + n_frames - 1``
    (``first`` from :meth:`ReplayDevice.start_pass`) -- all of them, not only the newest window as live
    recognition does, so a late poll at a fast replay loses no step.  Returns ``(rankings, done)``, ``done`` once
    the whole pass has arrived and was fed.
    """
    end = first + n_frames  # the first sample of the simulator's next loop
    newest = buffer.snapshot(last=1)
    if not newest.n_samples:
        return [], False
    newest = int(newest.counter[-1])
    fed = recognizer.last_counter if recognizer.last_counter is not None else first - 1
    block = buffer.snapshot(last=min(max(1, newest - fed), buffer.keep))
    keep = (block.counter > fed) & (block.counter >= first) & (block.counter < end)
    rankings = recognizer.feed(block.counter[keep], block.acc[keep], block.quat[keep], block.received[keep])
    return rankings, newest >= end - 1
