"""The ``--excerpts`` form of ``xmodal query``: the best excerpts of the library's documents, with times."""

from __future__ import annotations

import argparse


def print_excerpts(args: argparse.Namespace, collection, found) -> int:
    """One line per excerpt the search ``found``: rank, cost, start/end in seconds, class, file."""
    from app.state.retrieval.excerpts import nothing_found
    from app.state.retrieval.query import query_sequence

    hits, stats, query = found.hits, found.excerpt_stats, found.query
    frames, rate = len(query_sequence(query, args.feature_set)), collection.rate
    compared = f", sensors {' '.join(query.sensors)}" if not query.all_sensors else ""
    rule = found.options.excerpt_rule
    print(f"query {args.file}: {frames} frames ({frames / rate:.2f} s) at {rate:g} Hz, set "
          f"{args.feature_set}{compared}; best {args.k} excerpts by subsequence DTW ({rule.describe()}; hits "
          f"closer than {rule.gap(frames)} frames are one)")
    print(f"{'rank':>4}  {'cost':>12}  {'start s':>9} {'end s':>9}  {'class':<28} file")
    for position, hit in enumerate(hits, start=1):
        print(f"{position:>4}  {hit.cost:>12.6g}  {hit.start_s:>9.2f} {hit.end_s:>9.2f}  "
              f"{hit.record.label or '-':<28} {hit.record.path}")
    if not hits:
        print(nothing_found(query, collection, rule))
    total = sum(len(s) for s in collection.sequences)
    where = f"dask ({args.scheduler or 'LocalCluster'})" if stats is None else (
        f"{100 * stats.cell_fraction:.1f} % of the {stats.cells_brute_force:,} DTW cells computed")
    print(f"{len(collection)} documents, {total:,} frames ({total / rate / 3600:.2f} h); {where}; "
          f"{1000 * found.seconds:.1f} ms")
    return 0
