"""Live capture from Xsens MTx units and the Xbus Master, and a device simulator (no Qt).

Builds on the pure-bytes protocol layer :mod:`app.io.xbus`.

Modules
-------
port            : open a serial port 8N2 (RTS/DTR), errors that say what to do
link            : request/reply in Config state, baud-rate search and change
session         : :class:`MtxSession`: device info, configure, measure, stop
reader          : :class:`StreamReader` thread: port -> raw log -> parser -> buffer
buffer          : :class:`SampleBuffer`: thread-safe snapshot/drain for a GUI or the recorder
samples         : :class:`SampleBlock`, counter unwrapping, samples -> InertialRecording
rawlog          : crash-safe raw Xbus log (Configuration first)
replay          : :func:`replay_log`: log -> recording + report of what it lacks
recorder        : :class:`Recorder`: session + raw log + MT Manager exports
signals         : motion file / demo -> device-rate signals with the MTx noise model
simulator       : :class:`VirtualDevice`: virtual MTx / Xbus Master (+ simulator_config, sample_encoder)
faults          : :class:`FaultPlan`: corrupt, lost, error reply, disconnect
simulator_thread: the simulator's device loop, shared by its two transports:
protocol_xmodalsim: the pyserial URL ``xmodalsim://NAME``, the simulator in this process (every OS)
pty_server      : :class:`PtySimulator`: the simulator on a pseudo-terminal, for other programs (POSIX)
"""

from importlib import import_module

import serial

# pyserial looks up ``xmodalsim://`` as ``<package>.protocol_xmodalsim`` in these packages.
if __name__ not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append(__name__)

# Loaded on first use (PEP 562): the signal model pulls in scipy.signal and the demo performer (~1 s),
# which the desktop window should not pay before it shows.
_EXPORTS = {"SampleBuffer": "buffer", "MtxDeviceError": "errors", "MtxPortError": "errors",
            "MtxTimeoutError": "errors", "FaultPlan": "faults", "Recorder": "recorder", "replay_log": "replay",
            "SampleBlock": "samples", "DeviceInfo": "session", "MtxSession": "session",
            "SensorSignals": "signals", "load_signals": "signals", "VirtualDevice": "simulator"}
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
