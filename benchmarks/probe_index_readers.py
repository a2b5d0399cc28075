"""Readers of a library while ``index`` rewrites it: how many reads see damage that is not there.

Issue 22, defect 5: "8 of 30,342 reads during an ``index`` run reported a store missing".  This probe
indexes a folder of HDM05 takes into a library, then runs ``--runs`` index runs that each write a new
generation (one take added or removed in turn) while ``--readers`` processes open the library and read
every feature set in a loop (:class:`app.io.library.MotionLibrary`, as ``query`` does).  Every read
that raises is counted with its message.  The bar is 0 failed reads.

Run from the repository root::

    python benchmarks/probe_index_readers.py --runs 20 --readers 2
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
DATA = Path(os.environ.get("XMODAL_SHARED_DATA", REPO.parent / "shared" / "data"))


def reader(library: str, stop, results) -> None:
    from app.core.features.sets import FEATURE_SETS
    from app.io.library import MotionLibrary

    reads, failures = 0, collections.Counter()
    while not stop.is_set():
        for fs in FEATURE_SETS:
            reads += 1
            try:
                collection = MotionLibrary(library).features(fs)
                if not len(collection):
                    failures["no documents"] += 1
            except Exception as exc:  # noqa: BLE001 -- every failure is what this probe counts
                failures[f"{type(exc).__name__}: {str(exc)[-90:]}"] += 1
    results.put((reads, dict(failures)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=20, help="index runs, each writing a new generation")
    parser.add_argument("--readers", type=int, default=2, help="reader processes")
    parser.add_argument("--takes", type=int, default=40, help="HDM05 takes in the library")
    args = parser.parse_args()
    from app.io.library import index_folder

    work = Path(tempfile.mkdtemp(prefix="xmodal-probe-"))
    docs, spare = work / "docs", work / "spare"
    for folder in (docs / "asf", spare):
        folder.mkdir(parents=True)
    takes = sorted((DATA / "hdm05/cut_amc").rglob("HDM_dg_*.amc"), key=lambda p: p.stat().st_size)[:args.takes + 1]
    for path in takes[:-1]:
        shutil.copy(path, docs)
    shutil.copy(takes[-1], spare)
    shutil.copy(DATA / "hdm05/asf/HDM_dg.asf", docs / "asf")
    library = work / "lib"
    index_folder(docs, library)
    context = multiprocessing.get_context("fork")
    stop, results = context.Event(), context.Queue()
    procs = [context.Process(target=reader, args=(str(library), stop, results)) for _ in range(args.readers)]
    for proc in procs:
        proc.start()
    started = time.perf_counter()
    extra = docs / takes[-1].name
    for run in range(args.runs):
        if extra.exists():
            extra.unlink()
        else:
            shutil.copy(takes[-1], extra)
        report = index_folder(docs, library)
        assert report.added or report.removed, report.summary()
    seconds = time.perf_counter() - started
    stop.set()
    reads, failures = 0, collections.Counter()
    for _ in procs:
        n, f = results.get()
        reads += n
        failures.update(f)
    for proc in procs:
        proc.join()
    shutil.rmtree(work, ignore_errors=True)
    failed = sum(failures.values())
    print(f"{args.runs} index runs ({args.takes} takes, a new generation each) in {seconds:.0f} s, "
          f"{args.readers} readers: {reads:,} reads, {failed} failed (bar: 0); load {os.getloadavg()[0]:.1f}")
    for message, count in failures.most_common(10):
        print(f"  {count:>6}  {message}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
