"""The ``--excerpts`` form of ``xmodal query``: the best excerpts of the library's documents, with times."""

from __future__ import annotations

import argparse
import time


def print_excerpts(args: argparse.Namespace, collection, query) -> int:
    """Search and print one line per excerpt: rank, cost, start/end in seconds, class, file."""
    from app.io.errors import MotionFileError
    from app.io.library.excerpt_search import search_excerpts

    start = time.perf_counter()
    try:
        if args.scheduler or args.distributed:
            from app.io.cluster.ranking import dask_client
            with dask_client(args.scheduler) as client:
                hits, stats = search_excerpts(collection, query, args.k, client=client)
        else:
            hits, stats = search_excerpts(collection, query, args.k)
    except ValueError as exc:
        raise MotionFileError(args.file, str(exc)) from None
    seconds = time.perf_counter() - start
    rate = collection.rate
    print(f"query {args.file}: {len(query)} frames ({len(query) / rate:.2f} s) at {rate:g} Hz, set "
          f"{args.feature_set}; best {args.k} non-overlapping excerpts by subsequence DTW (accumulated cost)")
    print(f"{'rank':>4}  {'cost':>12}  {'start s':>9} {'end s':>9}  {'class':<28} file")
    for position, hit in enumerate(hits, start=1):
        print(f"{position:>4}  {hit.cost:>12.6g}  {hit.start_s:>9.2f} {hit.end_s:>9.2f}  "
              f"{hit.record.label or '-':<28} {hit.record.path}")
    if not hits:
        from app.core.dtw.excerpt.search import no_excerpt_reason
        print(no_excerpt_reason(len(query), [len(s) for s in collection.sequences]))
    total = sum(len(s) for s in collection.sequences)
    where = f"dask ({args.scheduler or 'LocalCluster'})" if stats is None else (
        f"{100 * stats.cell_fraction:.1f} % of the {stats.cells_brute_force:,} DTW cells computed")
    print(f"{len(collection)} documents, {total:,} frames ({total / rate / 3600:.2f} h); {where}; "
          f"{1000 * seconds:.1f} ms")
    return 0
