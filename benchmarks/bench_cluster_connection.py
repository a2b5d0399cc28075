"""The window's cluster search against one process: the same service call, wall time per search.

``python benchmarks/bench_cluster_connection.py [--workers 2] [--searches 5]``

The library is the screenshot's (``docs/make_cluster_search_screenshot.py``: 18 demo clips of 8 s) in a
temporary folder.  A :class:`app.state.retrieval.cluster.ClusterConnection` to a LocalCluster is made once (as
the window keeps it); each search is :func:`app.state.retrieval.service.search` with a query built from a file,
wall time, query building included, the first cluster search (which loads the shards) apart.  Prints the load.
The peer is one process: on a library this small the cluster's round trips are the cost, so it is slower.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    from app.io.library import MotionLibrary
    from app.state.retrieval import service
    from app.state.retrieval.cluster import ClusterChoice, ClusterConnection
    from app.state.retrieval.query import QueryDescription
    from app.state.retrieval.service import SearchOptions
    from docs.make_cluster_search_screenshot import make_library

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--searches", type=int, default=5)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        library_folder, query = make_library(Path(folder))
        library = MotionLibrary(library_folder)
        collection = library.features("ghat")
        description = QueryDescription("file", str(query))
        print(f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())} on {os.cpu_count()} cores; "
              f"{len(collection)} documents")
        connection = ClusterConnection(ClusterChoice("localcluster", args.workers))
        started = time.perf_counter()
        connection.connect()
        print(f"LocalCluster of {args.workers} workers started and connected in {time.perf_counter() - started:.2f} s")
        try:
            for mode in ("documents", "excerpts"):
                options = SearchOptions(mode, 10)

                def timed(opts, cluster=None):
                    start = time.perf_counter()
                    service.search(description, collection, opts, library.rate, cluster=cluster)
                    return time.perf_counter() - start
                local = [timed(options) for _ in range(args.searches)]
                sharded = connection.choice.options(options)
                first = timed(sharded, connection)
                kept = [timed(sharded, connection) for _ in range(args.searches)]
                print(f"{mode}: one process median {1000 * statistics.median(local):.0f} ms; LocalCluster first "
                      f"{first:.2f} s (loads the shards), then median {1000 * statistics.median(kept):.0f} ms, "
                      f"worst {1000 * max(kept):.0f} ms")
        finally:
            connection.close()
    return 0


if __name__ == "__main__":  # the LocalCluster's worker processes import this module again
    sys.exit(main())
