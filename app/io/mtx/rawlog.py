"""The raw Xbus log of a recording: every byte the device sent, crash-safe.

Format (``.xbus``): the device's Configuration message (MID 0x0D) as a complete
Xbus frame, then the bytes read from the port, unchanged and in order.  This is
what MT Manager's ``.mtb`` files hold too (Configuration first, then the raw
messages), so the log replays with any Xbus parser and keeps corrupted frames
as they arrived, for the replay report.

Crash safety: each chunk goes to the file with ``os.write`` as soon as it is
read (no user-space buffer, so a process killed with SIGKILL loses nothing it
has read), and ``os.fsync`` runs at least once per ``sync_interval`` seconds
while data arrives and when the log closes (so a power cut loses at most that
much).  Written by hand because the job is a dozen lines around ``os.write``.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Iterator

from app.io.xbus.constants import MID
from app.io.xbus.frames import build_frame

from app.io.errors import MotionFileError, check_regular_file

LOG_SUFFIX = ".xbus"


class RawLogWriter:
    """Append-only raw log, safe to write from the reader thread.

    Parameters
    ----------
    path : str or Path
        The log file; created (an existing file is refused, never truncated).
    configuration_payload : bytes
        Payload of the Configuration message, written first as a frame.
    sync_interval : float
        Longest time in seconds between an ``fsync`` and the data before it.
    """

    def __init__(self, path, configuration_payload: bytes, sync_interval: float = 0.5):
        self.path = Path(path)
        self.sync_interval = sync_interval
        self.bytes_written = 0
        self._lock = threading.Lock()
        self._dirty = False
        self._last_sync = time.monotonic()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # O_EXCL: a raw log is never replaced (the recorder picks a free take name first)
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
        except FileExistsError:
            raise MotionFileError(self.path, "a raw log of this name exists already; it is not overwritten "
                                             "(record into a new take)") from None
        except OSError as exc:
            raise MotionFileError(self.path, f"the raw log cannot be created ({exc.strerror or exc})") from None
        self.write(build_frame(MID.CONFIGURATION, configuration_payload))
        self.sync()

    def write(self, data: bytes) -> None:
        """Append ``data`` now; fsync if the last one is ``sync_interval`` old."""
        view = memoryview(data)
        with self._lock:
            if self._fd < 0:
                raise ValueError(f"{self.path}: the raw log is closed")
            while view:
                try:
                    written = os.write(self._fd, view)
                except OSError as exc:
                    raise MotionFileError(self.path, f"the raw log cannot be written "
                                                  f"({exc.strerror or exc}); is the disk full?") from None
                view = view[written:]
                self.bytes_written += written
            self._dirty = True
        self.tick()

    def tick(self) -> None:
        """fsync when data is waiting and ``sync_interval`` has passed (call often)."""
        if self._dirty and time.monotonic() - self._last_sync >= self.sync_interval:
            self.sync()

    def sync(self) -> None:
        """Force everything written so far to disk."""
        with self._lock:
            if self._fd >= 0:
                os.fsync(self._fd)
                self._dirty = False
                self._last_sync = time.monotonic()

    def close(self) -> None:
        """Sync and close (idempotent)."""
        self.sync()
        with self._lock:
            if self._fd >= 0:
                os.close(self._fd)
                self._fd = -1

    def __enter__(self) -> "RawLogWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def iter_log_chunks(path, chunk_size: int = 1 << 20) -> Iterator[bytes]:
    """The bytes of a log in chunks of ``chunk_size``.

    Raises MotionFileError naming the file when it cannot be read.
    """
    path = Path(path)
    check_regular_file(path, "a raw Xbus log")
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise MotionFileError(path, f"the raw log cannot be read ({exc.strerror or exc})") from None
    with handle:
        while True:
            chunk = handle.read(chunk_size)
            if not chunk:
                return
            yield chunk
