"""``xmodal query FILE --library LIB --set {a,ahat,ghat} [-k 10]``: the nearest documents of a motion."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from app.core.dtw.inputs import NORMALIZATIONS
from app.core.features import FEATURE_SETS

HELP = "rank the documents of a motion library by DTW distance to a query recording (exact)"


def add_dtw_arguments(parser: argparse.ArgumentParser) -> None:
    """--normalization and --band, shared with ``xmodal evaluate``."""
    parser.add_argument("--normalization", choices=NORMALIZATIONS, default="none",
                        help="ranking distance: none = accumulated DTW cost (the paper's, default); "
                             "path_length = cost / optimal path length; n_plus_m = cost / (n + m)")
    parser.add_argument("--band", type=int, help="Sakoe-Chiba radius in frames at the library rate (default: none)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="query: C3D, AMC, Xsens export or a folder of Xsens exports")
    parser.add_argument("--library", required=True, type=Path, metavar="LIB", help="library made by xmodal index")
    parser.add_argument("--set", dest="feature_set", required=True, choices=sorted(FEATURE_SETS),
                        help="feature set to compare")
    parser.add_argument("-k", type=int, default=10, help="how many documents (default 10)")
    add_dtw_arguments(parser)
    parser.add_argument("--strategy", choices=("auto", "pruned", "exhaustive"), default="auto",
                        help="exact search: pruned (lower bounds, early abandoning) or exhaustive (SIMD lanes); "
                             "auto picks the faster for the library (docs/performance.md)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places")
    parser.add_argument("--skeleton", help="ASF skeleton for an AMC query (default: found by name)")
    parser.add_argument("--placements", type=Path, help="virtual-sensor placement TOML (default: built-in HDM05)")


def run(args: argparse.Namespace) -> int:
    from app.core.retrieval.ranking import rank
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.io.library.extract import file_features
    from app.io.placements import read_placements
    from app.io.xsens_trial import load_device_mapping

    if args.k < 1:
        raise MotionFileError(args.library, f"-k must be at least 1, not {args.k}")
    library = MotionLibrary(args.library)
    collection = library.features(args.feature_set)
    if not len(collection):
        raise MotionFileError(args.library, f"holds no documents with the {args.feature_set} features")
    mapping = load_device_mapping(args.mapping) if args.mapping else None
    placements = read_placements(args.placements) if args.placements else None
    extracted = file_features(args.file, (args.feature_set,), library.rate, mapping=mapping,
                              placements=placements, skeleton=args.skeleton)
    if args.feature_set not in extracted.sequences:
        raise MotionFileError(args.file, extracted.skipped[args.feature_set])
    query = extracted.sequences[args.feature_set]
    start = time.perf_counter()
    try:
        result = rank(query, collection.dtw_library, args.k, band=args.band, normalization=args.normalization,
                      strategy=args.strategy)
    except ValueError as exc:
        raise MotionFileError(args.file, str(exc)) from None
    seconds = time.perf_counter() - start
    print(f"query {args.file}: {len(query)} frames at {library.rate:g} Hz, set {args.feature_set}, "
          f"normalization {args.normalization}, band {args.band if args.band is not None else 'none'}")
    print(f"{'rank':>4}  {'distance':>12}  {'class':<28} {'actor':<6} file")
    for position, (index, distance) in enumerate(zip(result.indices, result.distances), start=1):
        doc = collection.records[index]
        print(f"{position:>4}  {distance:>12.6g}  {doc.label or '-':<28} {doc.actor or '-':<6} {doc.path}")
    stats = result.stats
    print(f"{stats.dtw_completed} full DTW of {stats.n_documents} documents ({stats.dtw_abandoned} abandoned, "
          f"{stats.pruned_by_query_envelope + stats.pruned_by_document_envelope} pruned by lower bounds), "
          f"{1000 * seconds:.1f} ms")
    return 0
