"""``xmodal query FILE --library LIB --set {a,ahat,ghat} [-k 10] [--excerpts]``: the nearest documents of a
motion, or with ``--excerpts`` the best excerpts of (long) documents and where they are."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from app.core.dtw.pair.inputs import NORMALIZATIONS
from app.core.features import FEATURE_SETS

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
                        help="find the k best non-overlapping excerpts of the documents (subsequence DTW, exact; "
                             "an excerpt lasts half to twice the query) with their times, instead of ranking "
                             "whole documents")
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


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from app.core.retrieval.ranking import rank
    from app.core.retrieval.settings import sensor_columns
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.io.library.extract import file_features
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping

    if args.k < 1:
        raise MotionFileError(args.library, f"-k must be at least 1, not {args.k}")
    if args.feedback < 0 or args.feedback_weight <= 0:
        raise MotionFileError(args.library, f"--feedback {args.feedback} --feedback-weight {args.feedback_weight}: "
                                            "M must be >= 0 and W > 0")
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    placements = read_placements(args.placements) if args.placements else None
    extracted = file_features(args.file, (args.feature_set,), library.rate, mapping=mapping,
                              placements=placements, skeleton=args.skeleton, sensors=args.sensors, level=args.level)
    if args.feature_set not in extracted.sequences:
        raise MotionFileError(args.file, extracted.skipped[args.feature_set])
    query = extracted.sequences[args.feature_set]
    if args.excerpts:
        if args.sensors:  # the excerpt index holds every sensor's columns; a subset would compare unlike rows
            raise MotionFileError(args.library, "--excerpts compares all sensors; leave out --sensors")
        if args.feedback:
            raise MotionFileError(args.library, "--feedback ranks whole documents; leave it out with --excerpts")
        from app.commands._query_excerpts import print_excerpts
        return print_excerpts(args, collection, query)
    documents, arrays = collection.dtw_library, collection.sequences
    if args.sensors:
        columns = sensor_columns(args.feature_set, args.sensors)
        documents = arrays = [np.ascontiguousarray(doc[:, columns]) for doc in collection.sequences]
    start = time.perf_counter()
    try:
        if args.feedback:
            from app.core.retrieval.feedback import rank_with_feedback
            result = rank_with_feedback(query, documents, arrays, args.k, min(args.feedback, len(arrays)),
                                        args.feedback_weight, band=args.band, normalization=args.normalization)
        else:
            result = rank(query, documents, args.k, band=args.band, normalization=args.normalization,
                          strategy=args.strategy)
    except ValueError as exc:
        raise MotionFileError(args.file, str(exc)) from None
    seconds = time.perf_counter() - start
    print(f"query {args.file}: {len(query)} frames at {library.rate:g} Hz, set {args.feature_set}, "
          f"normalization {args.normalization}, band {args.band if args.band is not None else 'none'}, "
          f"sensors {' '.join(args.sensors) if args.sensors else 'all five'}{', levelled' if args.level else ''}"
          + (f", feedback from the {args.feedback} nearest x {args.feedback_weight:g}" if args.feedback else ""))
    print(f"{'rank':>4}  {'distance':>12}  {'class':<28} {'actor':<6} file")
    for position, (index, distance) in enumerate(zip(result.indices, result.distances), start=1):
        doc = collection.records[index]
        print(f"{position:>4}  {distance:>12.6g}  {doc.label or '-':<28} {doc.actor or '-':<6} {doc.path}")
    stats = result.stats
    classes = {}
    for index in result.indices:
        label = collection.records[index].label or "-"
        classes[label] = classes.get(label, 0) + 1
    print("classes among them: " + ", ".join(f"{c} {n}" for c, n in sorted(classes.items(), key=lambda x: -x[1])))
    print(f"{stats.dtw_completed} full DTW of {stats.n_documents} documents ({stats.dtw_abandoned} abandoned, "
          f"{stats.pruned_by_query_envelope + stats.pruned_by_document_envelope} pruned by lower bounds), "
          f"{1000 * seconds:.1f} ms")
    return 0
