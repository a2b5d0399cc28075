"""Write-fault families of the fuzz corpus: a nearly full disk, a read-only folder, two recorders into one
name, and session files opened by the window.

Like :mod:`fuzz_corpus`, every case is drawn from a generator seeded by ``(seed, family, number)``.

``full_disk``: a 2 MB tmpfs mounted in the case folder (``tmpfs-out``), filled to leave 0 KB to 1 MB
free, then a writing command (``index`` new or into an existing library, ``features`` CSV/NPZ,
``demo``, ``export-sensors``, ``evaluate``, ``record``, ``replay``) writes into it.  It must succeed or
refuse with one line naming the output; what existed on the disk before must be byte for byte as it
was (else *lost*).  ``read_only``: the same commands into a read-only tmpfs holding a library made
before it was remounted read-only, and ``query`` of that library, which must read it (readers write
nothing).  ``two_recorders``: a first ``record --out race`` started as its own process, the case's
recorder into the same name 0-3 s later, the first killed with SIGKILL at a random moment in a third
of the cases; every take and export either of them reports must be there, non-empty, in folders of
their own, and a killed recorder's files untouched (else *lost*).  ``session``: ``xmodal --smoke-test
F.xmodal.json`` with one field of a valid session file set to an edge value, or the file a FIFO,
JSON nested deeply, or not a session at all; it must play (exit 0) or fail with one line naming the
file.

The disk families need root (``mount``); without it they are skipped with a note by the runner.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from fuzz_corpus import DATA, Case, _rng

REPO = Path(__file__).resolve().parent.parent
MOUNT = "tmpfs-out"


def can_mount() -> bool:
    return os.geteuid() == 0 and shutil.which("mount") is not None


def _mount(point: Path, options: str) -> None:
    point.mkdir(exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], check=True,
                   capture_output=True)


def _umount(folder: Path) -> None:
    point = folder / MOUNT
    if os.path.ismount(point):
        subprocess.run(["umount", "-l", str(point)], capture_output=True)


def _fill(point: Path, leave_kb: int) -> None:
    stats = os.statvfs(point)
    free = stats.f_bavail * stats.f_frsize
    with open(point / "fill", "wb") as handle:
        try:
            handle.write(b"\0" * max(free - leave_kb * 1024, 0))
        except OSError:
            pass


def _snapshot(root: Path) -> dict:
    return {p: p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name not in ("fill", ".writer.lock")}


def _writing_command(src: dict, rng, out: str) -> tuple[list, str, dict]:
    """A writing command with its output under ``out`` (a path with ``{dir}``), what it is, and the
    files it reads that the case writes."""
    amc = src["library_query"]
    kind = rng.choice(("index", "index existing", "features csv", "features npz", "demo", "export-sensors",
                       "evaluate", "record", "replay"))
    if kind.startswith("index"):
        argv = ["index", str(amc.parent), "--out", f"{out}/lib", "--quiet"]
    elif kind.startswith("features"):
        argv = ["features", str(amc), "--set", "ghat", "--out", f"{out}/f.{kind.split()[1]}"]
    elif kind == "demo":
        argv = ["demo", "--out", f"{out}/demo"]
    elif kind == "export-sensors":
        argv = ["export-sensors", str(amc), "--out", f"{out}/exp"]
    elif kind == "evaluate":
        argv = ["evaluate", "--queries", str(amc), "--library", str(src["library"]), "--sets", "ghat",
                "--out", f"{out}/ev"]
    elif kind == "record":
        argv = ["record", "--port", "xmodalsim://demo?sensors=2", "--out", f"{out}/take", "--duration", "1"]
    else:
        from fuzz_corpus import recorder_log
        return (["replay", "{dir}/take.xbus", "--out", f"{out}/replay"], kind,
                {"take.xbus": src.setdefault("log", recorder_log())})
    return argv, kind, {}


def full_disk_case(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "full_disk", number)
    argv, kind, files = _writing_command(src, rng, f"{{dir}}/{MOUNT}")
    leave_kb = rng.choice((0, 4, 16, 48, 96, 160, 256, 400, 600, 1024))
    state = {}

    def prepare(folder: Path) -> None:
        _mount(folder / MOUNT, "size=2m")
        if kind == "index existing":
            shutil.copytree(src["library"], folder / MOUNT / "lib")
        _fill(folder / MOUNT, leave_kb)
        state["before"] = _snapshot(folder / MOUNT)

    def check(folder: Path, code) -> str | None:
        after = _snapshot(folder / MOUNT)
        # what existed stays as it was unless the command succeeded (index may then rewrite its library)
        if code != 0 and any(after.get(p) != data for p, data in state["before"].items()):
            return "lost"
        return None

    return Case("full_disk", number, f"{kind}, {leave_kb} KB free", files, argv, prepare, expect=(MOUNT,),
                check=check, cleanup=_umount)


def read_only_case(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "read_only", number)
    if rng.random() < 0.25:
        argv, kind = ["query", str(src["library_query"]), "--library", f"{{dir}}/{MOUNT}/lib", "--set", "ghat",
                      "-k", "3"], "query of a read-only library"
        files = {}
    else:
        argv, kind, files = _writing_command(src, rng, f"{{dir}}/{MOUNT}")

    def prepare(folder: Path) -> None:
        _mount(folder / MOUNT, "size=2m")
        shutil.copytree(src["library"], folder / MOUNT / "lib")
        subprocess.run(["mount", "-o", "remount,ro", str(folder / MOUNT)], check=True, capture_output=True)

    def check(folder: Path, code) -> str | None:
        return "other" if argv[0] == "query" and code != 0 else None  # reading writes nothing: must work

    return Case("read_only", number, kind, files, argv, prepare, expect=(MOUNT,), check=check, cleanup=_umount)


def _reported(text: str) -> list[str]:
    return [line.split(": ", 1)[1].strip() for line in text.splitlines() if line.startswith(("export: ", "raw log: "))]


def two_recorders_case(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "two_recorders", number)
    delay = rng.uniform(0.0, 3.0)
    kill_after = rng.uniform(0.5, 4.0) if rng.random() < 1 / 3 else None
    sensors = rng.choice((1, 2, 5))
    port = f"xmodalsim://demo?sensors={sensors}"
    state = {}

    def prepare(folder: Path) -> None:
        out = open(folder / ".first.out", "w")
        state["first"] = subprocess.Popen(
            [sys.executable, "-m", "app", "record", "--port", port, "--out", str(folder / "race"),
             "--duration", "2" if kill_after is None else "30"],
            cwd=REPO, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
            env=dict(os.environ, PYTHONPATH=str(REPO)))
        out.close()
        started = time.monotonic()
        if kill_after is not None:
            time.sleep(kill_after)
            state["first"].send_signal(signal.SIGKILL)
            state["first"].wait()
            state["killed"] = {p: p.stat().st_size for p in folder.rglob("race*/*")  # its take, not its marker
                               if p.is_file() and not p.name.startswith(".xmodal-recording")}
        time.sleep(max(delay - (time.monotonic() - started), 0))

    def check(folder: Path, code) -> str | None:
        first = state["first"]
        try:
            first.wait(timeout=120)
        except subprocess.TimeoutExpired:
            first.kill()
            first.wait()
            return "hang"
        if kill_after is None and first.returncode != 0:
            return "other"
        reported = _reported((folder / ".stdout").read_text(errors="replace") if code == 0 else "")
        if kill_after is None:
            reported += _reported((folder / ".first.out").read_text(errors="replace"))
        for name in reported:
            path = Path(name) if os.path.isabs(name) else folder / name
            if not path.is_file() or path.stat().st_size == 0:
                return "lost"
        for path, size in state.get("killed", {}).items():
            if not path.is_file() or path.stat().st_size != size:
                return "lost"  # the dead recorder's take must be left as it was
        folders = {Path(n).parent for n in reported}
        expected = (1 if kill_after is not None else 2) if code == 0 else (0 if kill_after is not None else 1)
        return None if len(folders) == expected else "lost"

    what = f"second recorder after {delay:.1f} s" + (f", first killed at {kill_after:.1f} s" if kill_after else "")
    argv = ["record", "--port", port, "--out", "{dir}/race", "--duration", "2"]
    return Case("two_recorders", number, what, {}, argv, prepare, expect=("race",), check=check,
                outputs=("race", "race-2", "race-3"))


def _session_value(rng):
    return rng.choice((0, -1, 5, 1e308, -1e308, float("nan"), float("inf"), "abc", "", [1], [[1]], {"a": 1},
                       None, True, [0, 0, 0], [1e9, 0, 0], "/etc/passwd", "x" * 5000, "\n", 10**30))


def session_case(src: dict, seed: int, number: int) -> Case:
    rng = _rng(seed, "session", number)
    base = {"format": "xmodal-session", "version": 1, "primary": str(SESSION_C3D), "measured": None,
            "offset_s": 0.0, "frame": 10, "sensor": "", "selection": "", "options": {"speed": 1.0},
            "camera": {"position": [4000.0, -3000.0, 2000.0], "focal_point": [0.0, 0.0, 900.0], "up": [0, 0, 1]}}
    kind = rng.choice(("field", "field", "field", "field", "option", "camera", "fifo", "deep", "not json",
                       "valid"))
    special = None
    if kind == "field":
        key = rng.choice(("primary", "measured", "offset_s", "frame", "sensor", "selection", "options", "camera",
                          "format", "version"))
        base[key] = _session_value(rng)
        what = f"{key} = {str(base[key])[:30]!r}"
    elif kind == "option":
        key = rng.choice(("speed", "labels", "trails", "loop"))
        base["options"][key] = _session_value(rng)
        what = f"options.{key} = {str(base['options'][key])[:30]!r}"
    elif kind == "camera":
        key = rng.choice(("position", "focal_point", "up"))
        base["camera"][key] = _session_value(rng)
        what = f"camera.{key} = {str(base['camera'][key])[:30]!r}"
    else:
        what = kind
    if kind == "fifo":
        def special(folder: Path) -> None:
            os.mkfifo(folder / "s.xmodal.json")
        files = {}
    elif kind == "deep":
        files = {"s.xmodal.json": b"[" * 200_000 + b"]" * 200_000}
    elif kind == "not json":
        files = {"s.xmodal.json": b"{not json"}
    else:
        files = {"s.xmodal.json": json.dumps(base).encode()}  # NaN and Infinity as Python's json writes them
    # a refusal names the session file, or the file it names that cannot be opened
    named = [Path(base[k]).name for k in ("primary", "measured") if isinstance(base.get(k), str)
             and len(Path(base[k]).name) >= 3]
    return Case("session", number, what, files, ["--smoke-test", "{dir}/s.xmodal.json"], special,
                expect=("s.xmodal.json", *named))


WRITE_FAMILIES = {"full_disk": full_disk_case, "read_only": read_only_case, "two_recorders": two_recorders_case,
                  "session": session_case}
NEEDS_MOUNT = ("full_disk", "read_only")
WEIGHTS = {"session": 0.2, "two_recorders": 0.4}  # a case of these takes 5-20 s: fewer of them
SESSION_C3D = DATA / "hdm05/c3d/HDM_dg_06-03_03_120.c3d"
