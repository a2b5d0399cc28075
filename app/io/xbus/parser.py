"""Streaming Xbus parser: bytes in arbitrary chunks -> :class:`Message` list.

It follows the receive state machine of Xsens's MTComm (spec section 2.2): hunt
for 0xFA, read the header, wait for the payload and checksum, and on a bad
checksum drop only the preamble and rescan the bytes already consumed, because
0xFA is common inside float data and an intact message may start within them.

With ``accept`` (used by log replay), a frame that passes its checksum is kept
only if its bus id, message id and length fit what the stream can hold, and a
candidate that would swallow the start of a following acceptable frame (one
that begins inside it and ends after it) loses to that frame: a false start
inside a corrupted frame passes its checksum about once in 256 tries, and
without these rules it would eat part of the next, intact frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .constants import MAX_PAYLOAD, PREAMBLE
from .frames import EXTENDED_LENGTH, Message

_PREAMBLE = bytes((PREAMBLE,))


@dataclass
class ParserStats:
    """What the parser accepted and dropped so far.

    Attributes
    ----------
    messages : int
        Frames delivered.
    bytes_skipped : int
        Bytes discarded while hunting for a valid frame (garbage, preambles of
        corrupted frames, an unfinished frame at :meth:`XbusParser.flush`).
    checksum_errors : int
        Candidate frames whose checksum did not verify.
    oversize_lengths : int
        Candidate frames announcing more than ``max_payload`` bytes.
    rejected : int
        Frames with a valid checksum refused by ``accept`` or because they would swallow
        a following valid frame (false starts).
    """

    messages: int = 0
    bytes_skipped: int = 0
    checksum_errors: int = 0
    oversize_lengths: int = 0
    rejected: int = 0


class XbusParser:
    """Incremental Xbus frame parser that never raises on its input.

    Parameters
    ----------
    max_payload : int
        Frames announcing a longer payload are treated as noise (the length
        byte was probably corrupted); default 8192 as in Xsens's CMT.
    accept : callable, optional
        ``accept(bus_id, mid, payload_length) -> bool``: which checksum-valid frames are real
        (default: all, as a live link needs).

    Examples
    --------
    >>> parser = XbusParser()
    >>> parser.feed(bytes.fromhex("FAFF3000"))
    []
    >>> parser.feed(bytes.fromhex("D1"))[0].mid == 0x30
    True
    """

    def __init__(self, max_payload: int = MAX_PAYLOAD,
                 accept: Callable[[int, int, int], bool] | None = None):
        self.max_payload = max_payload
        self.accept = accept
        self.stats = ParserStats()
        self._buffer = bytearray()

    @property
    def pending(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buffer)

    def feed(self, data: bytes) -> list[Message]:
        """Add received bytes and return every message they complete."""
        self._buffer += data
        return self._drain(final=False)

    def flush(self) -> list[Message]:
        """End of stream: deliver whatever complete frames remain behind an
        unfinished one and discard the rest (counted as skipped)."""
        return self._drain(final=True)

    def reset(self) -> None:
        """Forget buffered bytes (e.g. after reopening the port); keeps stats."""
        self.stats.bytes_skipped += len(self._buffer)
        self._buffer.clear()

    def _drain(self, final: bool) -> list[Message]:
        buf = self._buffer
        stats = self.stats
        out: list[Message] = []
        pos = 0
        end = len(buf)
        while pos < end:
            start = buf.find(_PREAMBLE, pos)
            if start < 0:
                stats.bytes_skipped += end - pos
                pos = end
                break
            stats.bytes_skipped += start - pos
            pos = start
            frame_end = self._frame_end(buf, pos, end)
            if frame_end is None:  # header or body incomplete
                if not final:
                    break
                stats.bytes_skipped += 1  # give up on this preamble, rescan after it
                pos += 1
                continue
            if frame_end < 0:  # oversize length: not a frame
                stats.oversize_lengths += 1
                stats.bytes_skipped += 1
                pos += 1
                continue
            if sum(buf[pos + 1:frame_end]) & 0xFF:
                stats.checksum_errors += 1
                stats.bytes_skipped += 1
                pos += 1
                continue
            if self.accept is not None:
                verdict = self._judge(buf, pos, frame_end, end, final)
                if verdict is None:  # a frame starting inside needs more bytes to be judged
                    break
                if not verdict:
                    stats.rejected += 1
                    stats.bytes_skipped += 1
                    pos += 1
                    continue
            if buf[pos + 3] == EXTENDED_LENGTH:
                payload = bytes(buf[pos + 6:frame_end - 1])
            else:
                payload = bytes(buf[pos + 4:frame_end - 1])
            out.append(Message(buf[pos + 2], payload, buf[pos + 1]))
            pos = frame_end
        del buf[:pos]
        stats.messages += len(out)
        return out

    def _acceptable(self, buf: bytearray, pos: int, frame_end: int) -> bool:
        length = frame_end - pos - (7 if buf[pos + 3] == EXTENDED_LENGTH else 5)
        return bool(self.accept(buf[pos + 1], buf[pos + 2], length))

    def _judge(self, buf: bytearray, pos: int, frame_end: int, end: int, final: bool) -> bool | None:
        """Whether the checksum-valid frame ``buf[pos:frame_end]`` is real: ``accept`` likes it and no
        acceptable frame starts inside it and runs past its end; None when that needs more bytes."""
        if not self._acceptable(buf, pos, frame_end):
            return False
        inner = buf.find(_PREAMBLE, pos + 1, frame_end)
        while inner >= 0:
            inner_end = self._frame_end(buf, inner, end)
            if inner_end is None and not final and end - inner < 6 + self.max_payload + 1:
                return None
            if inner_end is not None and inner_end > frame_end and not sum(buf[inner + 1:inner_end]) & 0xFF \
                    and self._acceptable(buf, inner, inner_end):
                return False
            inner = buf.find(_PREAMBLE, inner + 1, frame_end)
        return True

    def _frame_end(self, buf: bytearray, pos: int, end: int) -> int | None:
        """Index one past the checksum of the frame at ``pos``; None when more
        bytes are needed, -1 when the announced length is implausible."""
        if end - pos < 4:
            return None
        length = buf[pos + 3]
        head = 4
        if length == EXTENDED_LENGTH:
            if end - pos < 6:
                return None
            length = (buf[pos + 4] << 8) | buf[pos + 5]
            head = 6
        if length > self.max_payload:
            return -1
        frame_end = pos + head + length + 1
        return frame_end if frame_end <= end else None
