"""Compile the search kernels before the first search needs them.

numba compiles a kernel the first time it runs with a new signature (and writes
it to its on-disk cache, so later sessions only load it).  A fresh install's
first search compiled every kernel it met on the way: ~18 s of "searching …"
for what takes < 1 s the second time.  :func:`warm_up` runs the real path -- index
a folder, open the library, search it with a file query on every feature set,
rank with both strategies -- on two short synthetic clips in a temporary folder,
so every kernel a search uses is compiled (or loaded) by the time a user asks.
The window runs it on a task runner after its first paint; commands do not need it.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from app.core.retrieval.ranking import rank
from app.io.demo_files import write_class_clips
from app.io.library import index_folder
from app.state.retrieval.query import QueryDescription
from app.state.retrieval.search import Progress, ShouldStop, _never, _no_progress, open_library
from app.state.retrieval.service import SearchOptions, search

CLASSES = ("squat", "jumping_jack")  # two clips, so a library has more than the query
CLIP_S = 4.0  # the shortest clip the demo generator makes (3.5 s)


def warm_up(progress: Progress = _no_progress, should_stop: ShouldStop = _never) -> None:
    """Run index, open and search once on a throw-away library (``progress(done, total, message)``);
    ``should_stop()`` true ends it between steps (the window closing)."""
    with tempfile.TemporaryDirectory(prefix="xmodal-warmup-") as tmp:
        root, out = Path(tmp) / "clips", Path(tmp) / "library"
        write_class_clips(root, CLASSES, duration=CLIP_S)
        progress(0, 3, "preparing the search: reading features")
        index_folder(root, out)
        if should_stop():
            return
        progress(1, 3, "preparing the search: compiling the ranking kernels")
        opened = open_library(out)
        query = QueryDescription("file", str(next(root.rglob("*.c3d"))))
        progress(2, 3, "preparing the search: compiling the query path")
        for collection in opened.collections.values():
            if should_stop():
                return
            search(query, collection, SearchOptions("documents"), opened.library.rate)
            for strategy in ("exhaustive", "pruned"):  # a large library is searched with pruning
                rank(collection.sequences[0], collection.dtw_library, k=1, strategy=strategy)
        progress(3, 3, "search ready")
