"""What the store checksums cost: a reader's open (fingerprint only) against hashing every store on each open.

Readers compare each store's (size, mtime, ctime, inode) with the catalog's record and hash the file
only when it differs (:mod:`app.io.library.integrity`); ``index`` hashes every store on every run.
This prints, for a real library (default: HDM05 cut_amc indexed into ``XMODAL_CACHE``):

* the open of the library and of every feature set as ``query`` does it (median of ``--repeat``);
* the same open plus a full hash of every store (what verifying on every open would cost);
* an ``index`` run with nothing changed (it hashes every store), and the hash throughput, with what a
  full hash would cost a 1 GB store at that rate.

The bar: the fingerprint check adds under 1 ms to an open (one ``stat`` per store).

Run from the repository root::

    python benchmarks/bench_library_integrity.py [--library LIB] [--data DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return statistics.median(times) * 1000


def main() -> int:
    from app.core.features.sets import FEATURE_SETS
    from app.io.library import MotionLibrary, index_folder
    from app.io.library.integrity import digest, fingerprint
    from app.io.library.store import feature_file

    cache = Path(os.environ.get("XMODAL_CACHE", "/tmp/xmodal-cache"))
    data = Path(os.environ.get("XMODAL_SHARED_DATA", REPO.parent / "shared" / "data"))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=data / "hdm05" / "cut_amc")
    parser.add_argument("--library", type=Path, default=cache / "hdm05-integrity-library")
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()

    started = time.perf_counter()
    report = index_folder(args.data, args.library)  # builds it the first time; then records/verifies digests
    first = time.perf_counter() - started
    library = MotionLibrary(args.library)
    paths = [feature_file(args.library, fs, library.generation) for fs in FEATURE_SETS]
    size = sum(p.stat().st_size for p in paths)
    print(f"library {args.library}: {len(library.documents)} documents, stores {size / 1e6:.2f} MB "
          f"({report.summary()}; {first:.1f} s)")

    def open_all():
        lib = MotionLibrary(args.library)
        for fs in FEATURE_SETS:
            lib.features(fs)

    def open_and_hash():
        open_all()
        for path in paths:
            digest(path)

    opened = _median_ms(open_all, args.repeat)
    hashed = _median_ms(open_and_hash, args.repeat)
    stat_ms = _median_ms(lambda: [fingerprint(p) for p in paths], args.repeat * 10)
    started = time.perf_counter()
    index_folder(args.data, args.library)
    unchanged = time.perf_counter() - started
    hash_s = _median_ms(lambda: [digest(p) for p in paths], 5) / 1000
    rate = size / hash_s / 1e6 if hash_s else float("inf")
    print(f"open + every feature set (the reader, fingerprint check): {opened:.1f} ms (median of {args.repeat})")
    print(f"  of which the fingerprints of {len(paths)} stores: {stat_ms:.3f} ms (bar: < 1 ms)")
    print(f"open + a full hash of every store on each open: {hashed:.1f} ms (+{hashed - opened:.1f} ms, "
          f"{(hashed - opened) / opened:+.0%})")
    print(f"index with nothing changed (hashes every store): {unchanged:.2f} s; hashing alone {hash_s * 1000:.1f} ms "
          f"= {rate:.0f} MB/s, so a 1 GB store costs {1000 / rate:.1f} s per full check")
    print(f"load {os.getloadavg()[0]:.1f}")
    return 0 if stat_ms < 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
