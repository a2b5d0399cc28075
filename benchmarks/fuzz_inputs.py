"""Run the fuzz corpus (:mod:`fuzz_corpus`, :mod:`fuzz_faults`) through the ``xmodal`` command and count the outcomes.

Run from the repository root::

    python benchmarks/fuzz_inputs.py --cases 2000          # the full corpus, spread over the families
    python benchmarks/fuzz_inputs.py --cases 100 --family amc_asf --keep /tmp/bad   # keep failing cases

Each case is a folder of files, one of them mutated, and the command line that
reads it (``xmodal info FILE``, ``replay LOG``, ``query``/``index`` on a damaged
library).  Outcomes: ``accepted`` (exit 0 or replay's 1 "no sample"), ``refused``
(exit 2, one line of at most 300 characters naming the file, nothing before it),
and the defects ``segfault`` (any signal), ``exit3``, ``hang`` (over ``--timeout``
seconds), ``long`` (a message over 300 characters or over one line), ``warnings``
(anything printed before the error, e.g. a numpy RuntimeWarning), ``wrong_file``
(the message does not name the case's file), ``other`` (any other exit status).

``--mode exec`` (default) starts ``python -m app ARGS`` for every case, exactly
what a user runs.  ``--mode fork`` forks each case from one interpreter that has
already imported xmodal and calls the same ``app.main.main(ARGS)`` in the
child (its own process, so a segfault kills only the child), which saves the
~1.5 s of numpy/scipy imports per case; use it for quick rounds.  Every case
runs with its address space limited to ``--memory`` GB, so a reader that
allocates by what a file claims shows as ``exit3`` (MemoryError), not a
swapping machine.
"""

from __future__ import annotations

import argparse
import collections
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import fuzz_corpus  # noqa: E402
import fuzz_faults  # noqa: E402
import fuzz_values  # noqa: E402
import fuzz_writes  # noqa: E402

FAMILIES = {**fuzz_corpus.FAMILIES, **fuzz_faults.FAULT_FAMILIES, **fuzz_values.VALUE_FAMILIES,
            **fuzz_writes.WRITE_FAMILIES}

OUTCOMES = ("accepted", "refused", "segfault", "exit3", "hang", "long", "warnings", "wrong_file", "escaped",
            "lost", "other")
MAX_MESSAGE = 300


def classify(case, returncode: int | None, stderr: str) -> str:
    """The outcome of one case from its exit status and standard error."""
    if returncode is None:
        return "hang"
    if returncode < 0 or returncode >= 128:
        return "segfault"
    if returncode == 3:
        return "exit3"
    lines = [line for line in stderr.splitlines() if line.strip()]
    if returncode == 0 or (returncode == 1 and case.argv[0] == "replay"):
        return "warnings" if any("Warning" in line for line in lines) else "accepted"
    smoke = case.argv[0] == "--smoke-test"  # the window's smoke test fails with exit 1 and one FAILED line
    if returncode != (1 if smoke else 2):
        return "other"
    if case.argv[0] in ("index", "evaluate", "record"):  # they print progress lines; the error is the last one
        lines = lines[-1:]
    if len(lines) != 1:
        return "warnings" if len(lines) > 1 and "error" in lines[-1] else "long"
    if len(lines[0]) > MAX_MESSAGE:
        return "long"
    names = list(case.expect) or [Path(a).name for a in case.argv[1:] if "{dir}" in a or "/" in a]
    return "refused" if any(n and n in lines[0] for n in names) else "wrong_file"


def escaped(case, folder: Path, before: set) -> bool:
    """True when the command left a file in the case folder outside the folders it may write
    (``case.outputs``): a name from the file that became a path."""
    if not case.outputs:
        return False
    allowed = [folder / out for out in case.outputs]
    for path in folder.rglob("*"):
        if path.is_dir() or path in before or (path.parent == folder and path.name.startswith(".")):
            continue
        if not any(path.is_relative_to(a) for a in allowed):
            return True
    return False


def _limit_memory(gigabytes: float) -> None:
    limit = int(gigabytes * 2**30)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def _materialise(case, folder: Path) -> list[str]:
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    if case.special is not None:
        case.special(folder)
    return [a.replace("{dir}", str(folder)) for a in case.argv]


def run_exec(case, folder: Path, timeout: float, memory: float) -> tuple[int | None, str]:
    argv = _materialise(case, folder)
    try:
        with open(folder / ".stdout", "wb") as out:
            done = subprocess.run([sys.executable, "-m", "app", *argv], cwd=REPO, stdin=subprocess.DEVNULL,
                                  stdout=out, stderr=subprocess.PIPE, timeout=timeout,
                                  preexec_fn=lambda: _limit_memory(memory))
    except subprocess.TimeoutExpired:
        return None, ""
    return done.returncode, done.stderr.decode("utf-8", "replace")


# Held by a thread while it forks, prepares a case or prints: a child forked while the other thread held a
# lock (sys.stdout's, an import's) would inherit it held by a thread that does not exist in the child, and
# hang at its first print or import.
FORK_LOCK = threading.Lock()


def run_fork(case, folder: Path, timeout: float, memory: float) -> tuple[int | None, str]:
    with FORK_LOCK:
        argv = _materialise(case, folder)
        err_path = folder / ".stderr"
        pid = os.fork()
    if pid == 0:
        code = 1
        try:
            _limit_memory(memory)
            out = os.open(folder / ".stdout", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            err = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            os.dup2(out, 1)
            os.dup2(err, 2)
            from app.main import main
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:  # noqa: BLE001 -- what `python -m app` does with an uncaught exception
                import traceback
                traceback.print_exc()
                code = 1
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)
    deadline = time.monotonic() + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            return None, ""
        time.sleep(0.01)
    code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    return code, err_path.read_text("utf-8", "replace") if err_path.exists() else ""


def preload() -> None:
    """Import, once, what every case would import again (the commands and the readers), so a forked
    case costs its own work only."""
    import importlib

    import app.main
    app.main.build_parser()  # imports every command module
    for name in ("ezc3d", "app.io.c3d.file", "app.io.acclaim.amc", "app.io.acclaim.asf", "app.io.xsens.mtmanager",
                 "app.io.xsens.dot", "app.io.xsens.mvnx", "app.io.xsens.trial", "app.io.xsens.writer",
                 "app.io.mtx.replay", "app.io.library", "app.io.library.extract", "app.core.dtw",
                 "app.core.retrieval.ranking"):
        importlib.import_module(name)


def build_library(src: dict, folder: Path) -> None:
    """A small library of three HDM05 cut AMC files (with their ASF) for the library family."""
    docs = folder / "docs"
    (docs / "asf").mkdir(parents=True)
    cut = fuzz_corpus.DATA / "hdm05" / "cut_amc"
    for path in sorted(cut.rglob("HDM_dg_*.amc"), key=lambda p: p.stat().st_size)[:3]:
        shutil.copy(path, docs / path.name)
    shutil.copy(fuzz_corpus.DATA / "hdm05" / "asf" / "HDM_dg.asf", docs / "asf" / "HDM_dg.asf")
    subprocess.run([sys.executable, "-m", "app", "index", str(docs), "--out", str(folder / "lib"), "--quiet"],
                   cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    src["library"], src["library_query"] = folder / "lib", sorted(docs.glob("*.amc"))[0]


def per_family(families: list[str], total: int) -> dict[str, int]:
    """Cases per family: ``total`` spread by :data:`fuzz_writes.WEIGHTS` (1 unless said; slow families less)."""
    weights = {f: fuzz_writes.WEIGHTS.get(f, 1.0) for f in families}
    scale = total / sum(weights.values())
    return {f: max(int(w * scale), 1) for f, w in weights.items()}


def cases(families: list[str], total: int, seed: int, src: dict):
    for family, count in per_family(families, total).items():
        for number in range(count):
            yield FAMILIES[family](src, seed, number)


def start_display() -> subprocess.Popen | None:
    """An X server for the window's smoke test when there is none (VTK needs one to draw)."""
    if os.environ.get("DISPLAY") or shutil.which("Xvfb") is None:
        return None
    display = f":{90 + os.getpid() % 500}"
    server = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    os.environ["DISPLAY"] = display
    return server


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", type=int, default=400, help="total cases, spread evenly over the families")
    parser.add_argument("--family", action="append", choices=sorted(FAMILIES),
                        help="only these families (repeatable)")
    parser.add_argument("--seed", type=int, default=10)
    parser.add_argument("--mode", choices=("exec", "fork"), default="exec")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds before a case counts as a hang")
    parser.add_argument("--memory", type=float, default=4.0, help="address-space limit per case, GB")
    parser.add_argument("--keep", type=Path, help="copy the folder of every defective case here")
    args = parser.parse_args()
    families = args.family or list(FAMILIES)
    if not fuzz_writes.can_mount() and any(f in fuzz_writes.NEEDS_MOUNT for f in families):
        print(f"note: {', '.join(fuzz_writes.NEEDS_MOUNT)} skipped: mounting a tmpfs needs root", file=sys.stderr)
        families = [f for f in families if f not in fuzz_writes.NEEDS_MOUNT]
    src = fuzz_corpus.sources()
    work = Path(tempfile.mkdtemp(prefix="xmodal-fuzz-"))
    display = start_display() if "session" in families else None
    # the window's smoke test: its own settings, no frame-rate gate (the load is not the code's), no warm-up
    os.environ.update(XDG_CONFIG_HOME=str(work / "config"), XMODAL_SMOKE_MIN_SHARE="0", XMODAL_NO_WARMUP="1")
    if set(families) & {"library", "full_disk", "read_only"}:
        build_library(src, work / "library-source")
    if set(families) & {"full_disk", "read_only"}:  # the demo take is simulated once, then cached: not per case
        subprocess.run([sys.executable, "-m", "app", "demo"], cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    if args.mode == "fork":
        preload()
    runner = run_fork if args.mode == "fork" else run_exec
    counts: dict = collections.defaultdict(collections.Counter)
    defects = []
    start = time.perf_counter()

    def one(case):
        folder = work / f"{case.family}-{case.number}"
        folder.mkdir()
        before = {folder / name for name in case.files}
        try:
            code, stderr = runner(case, folder, args.timeout, args.memory)
            outcome = classify(case, code, stderr)
            if escaped(case, folder, before):
                outcome = "escaped"
            found = case.check(folder, code) if case.check is not None else None
            if found and outcome in ("accepted", "refused"):
                outcome = found
            if outcome not in ("accepted", "refused") and args.keep:
                shutil.copytree(folder, args.keep / folder.name, symlinks=True, dirs_exist_ok=True)
        except Exception as exc:  # noqa: BLE001 -- a case the runner could not set up is a defect of the runner
            code, stderr, outcome = None, f"runner: {type(exc).__name__}: {exc}", "other"
        finally:
            if case.cleanup is not None:
                case.cleanup(folder)
        shutil.rmtree(folder, ignore_errors=True)
        return case, outcome, code, stderr

    done = 0
    # every case made before the first fork: making one imports modules (the simulator, for a log), and a
    # child forked while the main thread is inside an import deadlocks on that module's lock
    todo = list(cases(families, args.cases, args.seed, src))
    with ThreadPoolExecutor(args.jobs) as pool:  # threads only wait for the child processes
        for case, outcome, code, stderr in pool.map(one, todo):
            counts[case.family][outcome] += 1
            done += 1
            if outcome not in ("accepted", "refused"):
                defects.append((case, outcome, code, stderr))
                last = (stderr.strip().splitlines() or [""])[-1]
                with FORK_LOCK:
                    print(f"  defect: {outcome} {case.family} #{case.number} ({case.what[:70]}) exit {code}: "
                          f"{last[:160]}", flush=True)
            if done % 100 == 0:  # partial counts, for a run that is stopped before its end
                with FORK_LOCK:
                    print(f"  {done} cases, {len(defects)} defects, {time.perf_counter() - start:.0f} s", flush=True)
    shutil.rmtree(work, ignore_errors=True)
    if display is not None:
        display.terminate()
    seconds = time.perf_counter() - start
    width = max(len(f) for f in families) + 2
    print(f"{'family':<{width}}{'cases':>6}" + "".join(f"{o:>11}" for o in OUTCOMES))
    total = collections.Counter()
    for family in families:
        row = counts[family]
        total.update(row)
        print(f"{family:<{width}}{sum(row.values()):>6}" + "".join(f"{row[o]:>11}" for o in OUTCOMES))
    print(f"{'all':<{width}}{sum(total.values()):>6}" + "".join(f"{total[o]:>11}" for o in OUTCOMES))
    print(f"{sum(total.values())} cases in {seconds:.0f} s (mode {args.mode}, {args.jobs} jobs, seed {args.seed}); "
          f"load {os.getloadavg()[0]:.1f}")
    for case, outcome, code, stderr in defects[:40]:
        last = (stderr.strip().splitlines() or [""])[-1]
        print(f"  {outcome:<10} {case.family} #{case.number} ({case.what[:70]}) exit {code}: {last[:160]}")
    return 1 if defects else 0


if __name__ == "__main__":
    sys.exit(main())
