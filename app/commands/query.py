"""``xmodal query FILE --library LIB --set {a,ahat,ghat} [-k 10] [--excerpts]``: the nearest documents of a
motion, or with ``--excerpts`` the best excerpts of (long) documents and where they are."""

from __future__ import annotations

import argparse
from pathlib import Path

from app.core.dtw.pair.inputs import NORMALIZATIONS
from app.core.features.sets import FEATURE_SETS

HELP = "rank the documents of a motion library by DTW distance to a query recording (exact)"


def add_dtw_arguments(parser: argparse.ArgumentParser) -> None:
    """--normalization and --band, shared with ``xmodal evaluate``."""
    parser.add_argument("--normalization", choices=NORMALIZATIONS, default="none",
                        help="ranking distance: none = accumulated DTW cost (the paper's, default); "
                             "path_length = cost / optimal path length; n_plus_m = cost / (n + m)")
    parser.add_argument("--band", type=int, help="Sakoe-Chiba radius in frames at the library rate (default: none)")


def add_feedback_arguments(parser: argparse.ArgumentParser) -> None:
    """--feedback and --feedback-weight (pseudo-relevance feedback, app.core.retrieval.feedback)."""
    parser.add_argument("--feedback", type=int, default=0, metavar="M",
                        help="re-rank by the query's M nearest documents' own distances (default 0: off)")
    parser.add_argument("--feedback-weight", type=float, default=1.0, metavar="W",
                        help="with --feedback: weight of their mean distance (default 1)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="query: C3D, AMC, Xsens export or a folder of Xsens exports")
    parser.add_argument("--library", required=True, type=Path, metavar="LIB", help="library made by xmodal index")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS),
                        help="feature set to compare")
    parser.add_argument("-k", type=int, default=10, help="how many documents (default 10)")
    add_dtw_arguments(parser)
    add_feedback_arguments(parser)
    parser.add_argument("--strategy", choices=("auto", "pruned", "exhaustive"), default="auto",
                        help="exact search: pruned (lower bounds, early abandoning) or exhaustive (SIMD lanes); "
                             "auto picks the faster for the library (docs/performance.md)")
    parser.add_argument("--excerpts", action="store_true",
                        help="find the k best separate excerpts of the documents (subsequence DTW, exact; "
                             "hits closer than half the query are one) with their times, instead of ranking "
                             "whole documents")
    parser.add_argument("--excerpt-tempo", type=int, choices=(2, 3), default=3,
                        help="with --excerpts: the largest speed ratio of a match, 3 (1/3x to 3x, default) or 2 "
                             "(1/2x to 2x)")
    parser.add_argument("--excerpt-cost", choices=("per-frame", "normalized", "accumulated"), default="per-frame",
                        help="with --excerpts: the mean cost per query frame (default; a match's length does not "
                             "count), the symmetric cost over query + excerpt frames, or the plain sum")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="with --excerpts: search shards of the library on this dask scheduler")
    parser.add_argument("--distributed", action="store_true",
                        help="with --excerpts: search shards on a dask LocalCluster (one worker per core)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC query (default: found by name)")
    parser.add_argument("--placements", type=Path, help="virtual-sensor placement TOML (default: built-in HDM05)")
    add_sensor_arguments(parser)


def add_sensor_arguments(parser: argparse.ArgumentParser) -> None:
    """--sensors, shared with ``xmodal evaluate``."""
    from app.core.placements import PAPER_SENSORS

    parser.add_argument("--sensors", nargs="+", choices=PAPER_SENSORS, metavar="PLACE",
                        help="compare only these body places on both sides, e.g. hip left_lower_leg "
                             f"right_lower_leg (default: all five: {' '.join(PAPER_SENSORS)})")
    parser.add_argument("--level", action="store_true",
                        help="turn each real unit into the library's sensor frame from its mean gravity direction "
                             "(units strapped on in any orientation; the rotation about the vertical stays unknown)")


def describe(args: argparse.Namespace) -> tuple:
    """The command line as the window's search service takes it: (QueryDescription, SearchOptions)."""
    from app.state.retrieval.query import QueryDescription
    from app.state.retrieval.service import SearchOptions

    description = QueryDescription("file", str(args.file), sensors=tuple(args.sensors) if args.sensors else None,
                                   feature_sets=(args.feature_set,), level=args.level, mapping=args.mapping,
                                   placements=args.placements, skeleton=args.skeleton)
    options = SearchOptions("excerpts" if args.excerpts else "documents", args.k, args.band, args.normalization,
                            args.strategy, args.feedback, args.feedback_weight, args.scheduler, args.distributed,
                            args.excerpt_tempo, args.excerpt_cost)
    return description, options


def run(args: argparse.Namespace) -> int:
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.state.retrieval.service import refusal, search

    description, options = describe(args)
    why = refusal(options)
    if why:  # said before the library or the file is read
        raise MotionFileError(args.library, why)
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    found = search(description, collection, options, library.rate)
    if args.excerpts:
        from app.commands._query_excerpts import print_excerpts
        return print_excerpts(args, collection, found)
    return print_ranking(args, collection, found)


def print_ranking(args: argparse.Namespace, collection, found) -> int:
    """One line per ranked document (rank, distance, class, actor, file), the classes among them, the work."""
    from app.state.retrieval.query import query_sequence
    from app.state.retrieval.search import class_tally

    result, query = found.ranking, found.query
    frames = len(query_sequence(query, args.feature_set))
    sensors = "all five" if query.all_sensors else " ".join(query.sensors)
    print(f"query {args.file}: {frames} frames at {collection.rate:g} Hz, set {args.feature_set}, "
          f"normalization {args.normalization}, band {args.band if args.band is not None else 'none'}, "
          f"sensors {sensors}{', levelled' if args.level else ''}"
          + (f", feedback from the {args.feedback} nearest x {args.feedback_weight:g}" if args.feedback else ""))
    print(f"{'rank':>4}  {'distance':>12}  {'class':<28} {'actor':<6} file")
    for position, (index, distance) in enumerate(zip(result.indices, result.distances), start=1):
        doc = collection.records[index]
        print(f"{position:>4}  {distance:>12.6g}  {doc.label or '-':<28} {doc.actor or '-':<6} {doc.path}")
    stats = result.stats
    print("classes among them: " + class_tally(collection.records, result.indices))
    print(f"{stats.dtw_completed} full DTW of {stats.n_documents} documents ({stats.dtw_abandoned} abandoned, "
          f"{stats.pruned_by_query_envelope + stats.pruned_by_document_envelope} pruned by lower bounds), "
          f"{1000 * found.seconds:.1f} ms")
    return 0
