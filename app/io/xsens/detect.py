"""Recognise an Xsens export by its content, so loaders can dispatch on it.

File extensions say little (MT Manager writes ``.txt``, DOT and some MT Manager
settings ``.csv``), so :func:`detect_xsens_format` reads the first lines.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

_SNIFF_BYTES = 8192
_DOT_PREAMBLE = ("sep=", "devicetag:", "outputrate:", "measurement mode:", "appversion:")
_MT_HEADER = ("// start time", "// update rate", "// sample rate", "// filter profile", "// scenario",
              "// firmware version")
_MT_COLUMNS = ("Acc_X", "Quat_q0", "Quat_w", "Mat[1][1]", "Gyr_X")


def detect_xsens_format(path) -> str | None:
    """The Xsens format of ``path`` from its first lines.

    Returns
    -------
    str or None
        ``"mtmanager"`` (MT Manager text export, either generation),
        ``"xsens_dot"`` (Xsens DOT CSV), ``"mvnx"`` (MVN XML), or None when the
        file is not one of these (or cannot be read).
    """
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return None  # a FIFO or device would block the read
        with open(path, "rb") as handle:
            head = handle.read(_SNIFF_BYTES)
    except OSError:
        return None
    if b"\x00" in head:
        return None
    text = head.decode("utf-8-sig", errors="replace")
    stripped = text.lstrip()
    if stripped.startswith("<") and "<mvnx" in text:
        return "mvnx"
    lines = [line.strip() for line in text.splitlines()[:40]]
    lowered = [line.lower() for line in lines]
    column_line = next((line for line in lines if line.startswith(("PacketCounter", "Counter"))), None)
    if any(line.startswith(_DOT_PREAMBLE) for line in lowered[:12]):
        if column_line and ("Quat_W" in column_line or "FreeAcc_X" in column_line or "Euler_X" in column_line):
            return "xsens_dot"
        return None
    if column_line is None:
        return None
    if any(line.startswith(_MT_HEADER) for line in lowered) or any(c in column_line for c in _MT_COLUMNS):
        return "mtmanager"
    return None
