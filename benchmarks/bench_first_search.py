"""First search after a fresh install: cold, and after the window's background warm-up, against the warm one.

Run from the repository root::

    python benchmarks/bench_first_search.py            # 12 clips of 6 s, about 3-4 minutes on a loaded machine

Builds a small library once, then runs fresh processes, each with an empty cache
(``XMODAL_CACHE`` in a new temporary folder, so numba's on-disk cache is empty):

* ``cold``: open the library, search (the first search), search again (the warm search);
* ``warmed``: run :func:`app.state.retrieval.warmup.warm_up` first, as the window does after its first
  paint, then open and search.

Prints the seconds of each and the ratio first / warm against the bar of issue 24 (<= 2x).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BAR = 2.0
CLASSES = ("walk", "squat", "jumping_jack")

CHILD = r"""
import json, sys, time
from pathlib import Path
t0 = time.perf_counter()
from app.state.retrieval.query import QueryDescription
from app.state.retrieval.search import open_library
from app.state.retrieval.service import SearchOptions, search
out = {"import_s": time.perf_counter() - t0}
if sys.argv[3] == "warmed":
    from app.state.retrieval.warmup import warm_up
    t = time.perf_counter(); warm_up(); out["warm_up_s"] = time.perf_counter() - t
t = time.perf_counter(); opened = open_library(sys.argv[1]); out["open_s"] = time.perf_counter() - t
query = QueryDescription("file", sys.argv[2])
for name in ("first_s", "second_s"):
    t = time.perf_counter()
    search(query, opened.collections["a"], SearchOptions("documents"), opened.library.rate)
    out[name] = time.perf_counter() - t
print(json.dumps(out))
"""


def build(root: Path) -> tuple[Path, Path]:
    from app.io.demo_files import write_class_clips
    from app.io.library import index_folder

    write_class_clips(root / "clips", CLASSES * 4, duration=6.0)
    index_folder(root / "clips", root / "library")
    return root / "library", sorted((root / "clips" / "squat").glob("*.c3d"))[0]


def run(library: Path, query: Path, mode: str) -> dict:
    with tempfile.TemporaryDirectory(prefix="xmodal-bench-cache-") as cache:
        env = dict(os.environ, XMODAL_CACHE=cache)
        env.pop("NUMBA_CACHE_DIR", None)
        done = subprocess.run([sys.executable, "-c", CHILD, str(library), str(query), mode], env=env,
                              capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="xmodal-bench-first-") as tmp:
        start = time.perf_counter()
        library, query = build(Path(tmp))
        print(f"library of {len(CLASSES) * 4} clips built in {time.perf_counter() - start:.1f} s")
        results = {mode: run(library, query, mode) for mode in ("cold", "warmed")}
    warm = results["cold"]["second_s"]
    for mode, r in results.items():
        extra = f", warm-up {r['warm_up_s']:.1f} s (background, after the first paint)" if "warm_up_s" in r else ""
        print(f"{mode:7s} open {r['open_s']:.1f} s{extra}; first search {r['first_s']:.2f} s, "
              f"second {r['second_s']:.2f} s")
    for mode in ("cold", "warmed"):
        ratio = results[mode]["first_s"] / warm
        print(f"{mode:7s} first / warm search = {ratio:.1f}x  (bar <= {BAR:g}x: "
              f"{'met' if ratio <= BAR else 'NOT met'})")


if __name__ == "__main__":
    main()
