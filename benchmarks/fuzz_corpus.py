"""Seeded mutations of the real recordings in ../shared/data, for the fuzz tests and ``fuzz_inputs.py``.

A *case* is a small folder of files (one of them mutated) plus the ``xmodal``
arguments that read it.  Every family draws its cases from a
:class:`random.Random` seeded by ``(seed, family, number)``, so case 17 of a
family is the same bytes on every run and machine, and a failing case can be
written out and re-run by hand (``fuzz_inputs.py --keep``).

Families: ``c3d_random`` (byte flips, words set to extremes, truncation, copied
blocks anywhere in the first 8 KB), ``c3d_param_byte`` (one byte of the
parameter section), ``amc_asf``, ``mtmanager`` (the three MT Manager dialects),
``dot_mvnx`` and ``xbus_log`` (damaged recorder logs and the MTData2 streams);
the fault families (damaged libraries, FIFOs and devices) are in :mod:`fuzz_faults`.
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"

BAD_TOKENS = ["nan", "NaN", "inf", "-inf", "1e309", "-1e309", "99999999999999999999", "-1", "0", "", "x",
              "1,5", "\x00", "-0", "1e-320", "2147483647", "-2147483648", "4294967296", "0x10", "1e5", "--",
              "Y" * 50_000]
_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


@dataclass
class Case:
    """Files to write (name -> bytes), the command line (``{dir}`` = the case folder), a label."""

    family: str
    number: int
    what: str
    files: dict = field(default_factory=dict)
    argv: list = field(default_factory=list)
    special: Callable[[Path], None] | None = None  # makes FIFOs and the like in the case folder
    expect: tuple = ()  # what a refusal must name (default: the case's files)
    outputs: tuple = ()  # folders (relative) the command may write into; a file elsewhere is "escaped"
    check: Callable[[Path, int | None], str | None] | None = None  # after the run: a defect it finds, or None
    cleanup: Callable[[Path], None] | None = None  # after the run and the check (unmount, say)


# -- mutators ---------------------------------------------------------------------------------------------
def mutate_text(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    """One to three edits of a text file; returns the bytes and what was done."""
    done = []
    for _ in range(rng.choice((1, 1, 1, 2, 3))):
        lines = data.split(b"\n")
        kind = rng.choice(("token", "token", "token", "delete", "duplicate", "truncate", "garbage", "swap",
                           "bytes", "latin"))
        if kind == "token":
            matches = list(_NUMBER.finditer(data))
            if matches:
                m = rng.choice(matches)
                token = rng.choice(BAD_TOKENS).encode("latin-1")
                data = data[:m.start()] + token + data[m.end():]
                done.append(f"token {m.group()[:12]!r}->{token[:12]!r}")
                continue
        if kind == "delete" and len(lines) > 1:
            k = rng.randrange(len(lines))
            data = b"\n".join(lines[:k] + lines[k + 1:])
        elif kind == "duplicate":
            k = rng.randrange(len(lines))
            data = b"\n".join(lines[:k + 1] + [lines[k]] * rng.choice((1, 2, 50)) + lines[k + 1:])
        elif kind == "truncate":
            data = data[:rng.randrange(len(data) + 1)]
        elif kind == "garbage":
            k = rng.randrange(len(lines) + 1)
            junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 80)))
            data = b"\n".join(lines[:k] + [junk] + lines[k:])
        elif kind == "swap" and len(lines) > 2:
            a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[a], lines[b] = lines[b], lines[a]
            data = b"\n".join(lines)
        elif kind == "latin":
            k = rng.randrange(len(data) + 1)
            data = data[:k] + rng.choice((b"\xff\xfe", b"\xe9", b"\x80\x81", b"\r", b"\t\t")) + data[k:]
        else:
            data = flip_bytes(data, rng, rng.randrange(1, 6))
        done.append(kind)
    return data, ", ".join(done)


def flip_bytes(data: bytes, rng: random.Random, n: int, lo: int = 0, hi: int | None = None) -> bytes:
    out = bytearray(data)
    hi = len(out) if hi is None else min(hi, len(out))
    for _ in range(n):
        if hi > lo:
            out[rng.randrange(lo, hi)] = rng.randrange(256)
    return bytes(out)


def mutate_binary(data: bytes, rng: random.Random, region: int | None = None) -> tuple[bytes, str]:
    """Byte flips, extreme words, truncation, copied or inserted blocks (in the first ``region`` bytes)."""
    hi = len(data) if region is None else min(region, len(data))
    kind = rng.choice(("flip", "flip", "word", "truncate", "copy", "insert"))
    if kind == "flip":
        n = rng.randrange(1, 9)
        return flip_bytes(data, rng, n, 0, hi), f"flip {n}"
    if kind == "word":
        k = rng.randrange(max(hi - 1, 1))
        word = rng.choice((b"\x00\x00", b"\xff\xff", b"\xff\x7f", b"\x00\x80", b"\x01\x00"))
        return data[:k] + word + data[k + 2:], f"word@{k}={word.hex()}"
    if kind == "truncate":
        k = rng.randrange(len(data))
        return data[:k], f"truncate@{k}"
    if kind == "copy":
        a = rng.randrange(len(data))
        block = data[a:a + rng.choice((16, 100, 512, 4096))]
        k = rng.randrange(len(data))
        return data[:k] + block + data[k:], f"copy {len(block)}@{k}"
    k = rng.randrange(hi)
    block = rng.choice((b"\x00", b"\xff")) * rng.choice((1, 7, 64, 512))
    return data[:k] + block + data[k:], f"insert {len(block)}@{k}"


# -- sources ------------------------------------------------------------------------------------------------
def _head(path: Path, lines: int) -> bytes:
    return b"\n".join(path.read_bytes().split(b"\n")[:lines]) + b"\n"


def sources(data: Path = DATA) -> dict:
    """The real files each family mutates (shortened where long, so a case runs in a second)."""
    hdm = data / "hdm05"
    amc = sorted((hdm / "cut_amc").rglob("HDM_dg_*.amc"), key=lambda p: p.stat().st_size)[0]
    return {
        "c3d": [data / "hdm05/c3d/HDM_dg_06-03_03_120.c3d", data / "c3d_misc/Optotrak.c3d",
                data / "c3d_misc/BTS.c3d", data / "c3d_misc/FP_Type1.c3d", data / "c3d_misc/C3DRotationExample.c3d",
                data / "c3d_misc/Kistler.c3d"],
        "amc": (amc.name, amc.read_bytes(), (hdm / "asf/HDM_dg.asf").read_bytes()),
        "mtmanager": [("neura.txt", _head(sorted((data / "xsens/neura_sparse_walk").glob("*_00B40B91.txt"))[0], 300)),
                      ("mtx.txt", _head(data / "xsens/mtx_skinematics/data_xsens.txt", 300)),
                      ("opensense.txt", _head(sorted((data / "xsens/opensense").glob("*.txt"))[0], 200))],
        "dot": [("dot.csv", _head(sorted((data / "xsens/dot").glob("*.csv"))[0], 300))],
        "mvnx": [("meri.mvnx", (data / "xsens/mvnx/Meri-020.mvnx").read_bytes()),
                 ("mocap.mvnx", (data / "xsens/mvnx/test_mocap.mvnx").read_bytes())],
        "mtdata2": sorted((data / "xsens/mtdata2").glob("*/output.bin")),
    }


def _rng(seed: int, family: str, number: int) -> random.Random:
    return random.Random(f"{seed}:{family}:{number}")


def c3d_random(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "c3d_random", number)
    path = rng.choice(src["c3d"])
    data, what = mutate_binary(path.read_bytes(), rng, region=8192)
    return Case("c3d_random", number, f"{path.name}: {what}", {"take.c3d": data}, ["info", "{dir}/take.c3d"])


def c3d_param_byte(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "c3d_param_byte", number)
    path = rng.choice(src["c3d"])
    data = bytearray(path.read_bytes())
    start = (data[0] - 1) * 512
    end = min(start + data[start + 2] * 512, len(data))
    k = rng.randrange(start, end)
    value = rng.choice((0, 1, 0x7F, 0x80, 0xFF, rng.randrange(256)))
    data[k] = value
    return Case("c3d_param_byte", number, f"{path.name}: byte {k} = {value:#04x}", {"take.c3d": bytes(data)},
                ["info", "{dir}/take.c3d"])


def amc_asf(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "amc_asf", number)
    name, amc, asf = src["amc"]
    if rng.random() < 0.5:
        amc, what = mutate_text(amc, rng)
        what = f"AMC: {what}"
    else:
        asf, what = mutate_text(asf, rng)
        what = f"ASF: {what}"
    return Case("amc_asf", number, what, {name: amc, "skeleton.asf": asf},
                ["info", f"{{dir}}/{name}", "--skeleton", "{dir}/skeleton.asf"])


def mtmanager(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "mtmanager", number)
    name, text = rng.choice(src["mtmanager"])
    data, what = mutate_text(text, rng)
    return Case("mtmanager", number, f"{name}: {what}", {name: data}, ["info", f"{{dir}}/{name}"])


def dot_mvnx(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "dot_mvnx", number)
    name, text = rng.choice(src["dot"] + src["mvnx"])
    if name.endswith(".mvnx") and rng.random() < 0.3:  # attribute values: counts, indices, encoding
        attrs = list(re.finditer(rb'(index|segmentCount|sensorCount|frameRate|encoding|time|ms)="([^"]*)"', text))
        m = rng.choice(attrs)
        value = rng.choice(("2147483647", "-1", "0", "nan", "UTF-1", "1e309", "", "99999999999999999999"))
        data, what = text[:m.start(2)] + value.encode() + text[m.end(2):], f"{m.group(1).decode()}={value}"
    else:
        data, what = mutate_text(text, rng)
    return Case("dot_mvnx", number, f"{name}: {what}", {name: data}, ["info", f"{{dir}}/{name}"])


FAMILIES = {"c3d_random": c3d_random, "c3d_param_byte": c3d_param_byte, "amc_asf": amc_asf,
            "mtmanager": mtmanager, "dot_mvnx": dot_mvnx}


def recorder_log(n_sensors: int = 3, n: int = 300) -> bytes:
    """A clean raw log as ``xmodal record`` writes it (Configuration frame, then MTData), from the simulator."""
    from app.io.mtx.signals import synthetic_signals
    from app.io.mtx.simulator import VirtualDevice
    from app.io.xbus import messages as xm
    from app.io.xbus.configuration import encode_configuration
    from app.io.xbus.constants import MID
    from app.io.xbus.frames import build_frame
    from app.io.xbus.parser import XbusParser

    device = VirtualDevice(synthetic_signals(n_sensors, 200), baudrate=921600)
    for k in range(1, n_sensors + 1):
        device.handle(XbusParser().feed(xm.set_output_mode(0x0006, k))[0], 0.0)
        device.handle(XbusParser().feed(xm.set_output_settings(0, k))[0], 0.0)
    device.handle(XbusParser().feed(xm.go_to_measurement())[0], 0.0)
    frames = [f for _, f in device.due_samples(n / 100.0 + 1e-9)]
    return build_frame(MID.CONFIGURATION, encode_configuration(device.configuration())) + b"".join(frames)


def xbus_log(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "xbus_log", number)
    if rng.random() < 0.3:
        path = rng.choice(src["mtdata2"])
        data, name = path.read_bytes(), f"mtdata2/{path.parent.name}"
    else:
        data, name = src.setdefault("log", recorder_log()), "recorder log"
    kind = rng.random()
    if kind < 0.2:  # a block of the log written twice (what a retried write can do)
        a = rng.randrange(len(data) // 2)
        block = data[a:a + rng.choice((200, 2000, 8000))]
        k = rng.randrange(a + len(block), len(data) + 1)
        data, what = data[:k] + block + data[k:], f"duplicated {len(block)} bytes@{k}"
    elif kind < 0.35:  # a false frame start with a plausible length inside the stream
        k = rng.randrange(len(data))
        fake = bytes((0xFA, rng.choice((0xFF, 0x01, 0xF1)), rng.choice((0x32, 0x36, 0xBE)), rng.randrange(256)))
        data, what = data[:k] + fake + data[k:], f"false start {fake.hex()}@{k}"
    else:
        data, what = mutate_binary(data, rng)
    return Case("xbus_log", number, f"{name}: {what}", {"take.xbus": data},
                ["replay", "{dir}/take.xbus", "--out", "{dir}/out"])


FAMILIES["xbus_log"] = xbus_log
