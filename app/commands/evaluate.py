"""``xmodal evaluate``: the paper's retrieval evaluation (confusion, true matches, max F, Fig. 4).

Either labelled queries against a library (``--queries … --library LIB``) or the
cross-modal HDM05 benchmark (``--benchmark hdm05 --data DIR``: database = actors
bd, bk, dg as virtual sensors; queries = actors mm, tr as simulated MTx).  The
benchmark chooses its settings by leave-one-actor-out validation among the
database actors, then reports once on the query actors
(:mod:`app.experiments.hdm05.protocol_run`); ``--classical`` runs the paper's setting
(or ``--normalization``/``--band``) alone, as before.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from app.core.features.sets import FEATURE_SETS

HELP = "evaluate cross-modal retrieval like the paper's Fig. 4 (CSV, Markdown and PNG), or run the HDM05 benchmark"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from app.commands.query import add_dtw_arguments, add_sensor_arguments

    parser.add_argument("--queries", nargs="+", metavar="PATH",
                        help="query files, folders of them (class from the name or folder) or a query library")
    parser.add_argument("--library", type=Path, metavar="LIB",
                        help="the library to search (for --benchmark: where to build it, default in the cache)")
    parser.add_argument("--benchmark", choices=["hdm05", "reconstruction", "neura-reconstruction"],
                        help="run a built-in benchmark instead of --queries (reconstruction: full-body motion from "
                             "five units, leave one actor out on the HDM05 cuts, realistic sensor errors; "
                             "neura-reconstruction: the real Neura walk's units against its Vicon joint centres)")
    parser.add_argument("--data", type=Path, metavar="DIR", help="benchmark data (the HDM05 folder with cut_amc/)")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="folder for the results")
    parser.add_argument("--sets", nargs="+", default=list(FEATURE_SETS), choices=sorted(FEATURE_SETS), metavar="SET",
                        help="feature sets (default: a ahat ghat)")
    parser.add_argument("--top", type=int, default=10, help="best-ranked documents for confusion/true matches")
    add_dtw_arguments(parser)
    add_sensor_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="benchmark: seed of the simulated mounting and noise")
    parser.add_argument("--mounting-deg", type=float, default=5.0,
                        help="benchmark: mounting rotation per sensor, degrees (default 5)")
    parser.add_argument("--mounting-cm", type=float, default=2.0,
                        help="benchmark: mounting displacement per sensor, cm (default 2)")
    parser.add_argument("--limit-per-class", type=int, help="benchmark --classical: at most this many queries per class")
    parser.add_argument("--classical", action="store_true",
                        help="benchmark: only the given setting (--normalization, --band), no validation")
    parser.add_argument("--database-actors", nargs="+", metavar="ACTOR",
                        help="benchmark: the database actors (default bd bk dg)")
    parser.add_argument("--query-actors", nargs="+", metavar="ACTOR",
                        help="benchmark: the query actors (default mm tr)")
    parser.add_argument("--grid", choices=("full", "quick"), default="full",
                        help="benchmark: the settings grid searched by validation (quick: 24 settings)")
    parser.add_argument("--errors", choices=("benchmark", "realistic"), default="benchmark",
                        help="benchmark: query sensor errors: the benchmark's (--mounting-deg/--mounting-cm) or "
                             "realistic (±15° mounting, ±5 cm along the limb, wobble, the Neura walk's residuals)")
    parser.add_argument("--walk", type=Path, metavar="DIR",
                        help="benchmark: the Neura Sparse walk folder (default: xsens/neura_sparse_walk beside "
                             "--data); its residuals and its real units as a query")
    parser.add_argument("--no-degradation", action="store_true", help="benchmark: skip the degradation study")
    parser.add_argument("--distributed", action="store_true",
                        help="compute the distances on a dask LocalCluster (default: single process, all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="compute on this dask scheduler (tcp://host:8786)")
    parser.add_argument("--workers", type=int, help="workers of the LocalCluster (default: one per core)")
    parser.add_argument("--mapping", type=Path, help="TOML mapping Xsens device ids to body places (queries)")
    parser.add_argument("--placements", type=Path, help="virtual-sensor placement TOML (default: built-in HDM05)")
    from app.commands._evaluate_reconstruction import add_arguments as add_reconstruction_arguments
    add_reconstruction_arguments(parser)
    from app.commands._evaluate_neura import add_arguments as add_neura_arguments
    add_neura_arguments(parser)


def _benchmark_inputs(args, progress):
    from app.core.retrieval.hdm05 import DATABASE_ACTORS, QUERY_ACTORS, paper_value
    from app.core.retrieval.simulation import QuerySimulation
    from app.io.errors import MotionFileError
    from app.experiments.hdm05.benchmark import benchmark_library_folder, build_database, simulated_queries
    from app.paths import cache_dir

    if args.data is None:
        raise MotionFileError("--benchmark hdm05", "needs --data DIR (the HDM05 folder with cut_amc/)")
    folder = args.library or benchmark_library_folder(args.data, cache_dir())  # one per data folder
    library, report = build_database(args.data, folder, progress=progress)
    print(f"database {folder}: {report.summary()}")
    setup = QuerySimulation(angle_deg=args.mounting_deg, offset_m=args.mounting_cm / 100.0)
    queries = simulated_queries(args.data, rate=library.rate, setup=setup, seed=args.seed,
                                feature_sets=tuple(args.sets), limit_per_class=args.limit_per_class,
                                progress=progress)
    lines = [f"database: HDM05 cut motions of actors {', '.join(DATABASE_ACTORS)} ({len(library.documents)} "
             f"documents), virtual sensors from the skeleton (built-in bone placements)",
             f"queries: HDM05 cut motions of actors {', '.join(QUERY_ACTORS)} ({len(queries)} queries), "
             + setup.describe() + f", seed {args.seed}",
             "paper values: Sect. 4.2 of the paper where an HDM05 class corresponds to one of its classes "
             "(jogLeftCircle4StepsRstart ~ JO, rotateArmsBothBackward1Reps ~ RB); the paper's queries were real "
             "MTx recordings and its ten classes differ"]
    return library, queries, lines, paper_value


def _walk(args):
    from app.io.errors import MotionFileError
    from app.experiments.neura_walk import walk_folder

    if args.walk is not None:
        return walk_folder(args.walk)
    try:
        return walk_folder(args.data.parent)
    except MotionFileError:
        print("no Neura Sparse walk beside --data: no measured residuals, no real query (give --walk DIR)")
        return None


def _realistic_setup(walk):
    from app.core.retrieval.simulation import QuerySimulation
    from app.experiments.neura_walk import walk_residuals

    residuals = walk_residuals(walk) if walk is not None else ()
    return QuerySimulation(angle_deg=15.0, angle_uniform=True, offset_m=0.0, along_m=0.05, wobble_deg=3.0,
                           wobble_m=0.005, residuals=residuals, residual_scale=1.0 if residuals else 0.0)


def _validated_benchmark(args, progress) -> int:
    from app.core.placements import PAPER_SENSORS
    from app.core.retrieval.hdm05 import DATABASE_ACTORS, QUERY_ACTORS
    from app.core.retrieval.simulation import QuerySimulation
    from app.core.retrieval.validation import quick_grid, settings_grid
    from app.io.errors import MotionFileError
    from app.experiments.hdm05.protocol_run import run_benchmark
    from app.paths import cache_dir

    if args.data is None:
        raise MotionFileError("--benchmark hdm05", "needs --data DIR (the HDM05 folder with cut_amc/)")
    walk = _walk(args)
    sensors = tuple(args.sensors or PAPER_SENSORS)
    setup = (_realistic_setup(walk) if args.errors == "realistic"
             else QuerySimulation(angle_deg=args.mounting_deg, offset_m=args.mounting_cm / 100.0))
    start = time.perf_counter()
    result, written = run_benchmark(
        args.data, cache_dir() / "hdm05-protocol", args.out,
        database_actors=tuple(args.database_actors or DATABASE_ACTORS),
        query_actors=tuple(args.query_actors or QUERY_ACTORS), setup=setup, seed=args.seed,
        grid=quick_grid(sensors) if args.grid == "quick" else settings_grid(sensors), sensors=sensors, walk=walk,
        run_degradation=not args.no_degradation, progress=progress)
    best = result.chosen["best"]
    print(f"database actors {' '.join(result.database_actors)} ({result.n_documents} documents), query actors "
          f"{' '.join(result.query_actors)} ({result.n_queries} queries); {result.setup.describe()}")
    print(f"validated {len(result.candidates)} settings by leave-one-actor-out on the database actors")
    for name, c in result.chosen.items():
        if name != "best":
            print(f"{name:>16}: validation {c.score:.3f}  test {result.test[name].mean_max_f:.3f}  "
                  f"({c.settings.describe()})")
    print(f"chosen overall: {best.settings.describe()}: validation {best.score:.3f}, test "
          f"{result.test['best'].mean_max_f:.3f}; classical test (the paper's protocol) "
          + ", ".join(f"{fs} {e.mean_max_f:.3f}" for fs, e in result.classical.items())
          + f"; equal class sizes: best {result.equal_test['best'].mean_max_f:.3f}, paper's protocol "
          + ", ".join(f"{fs} {e.mean_max_f:.3f}" for fs, e in result.equal_classical.items())
          + f"; chance {result.test['best'].mean_chance:.3f}")
    print(f"{time.perf_counter() - start:.0f} s; wrote {len(written)} files to {args.out} (protocol.md)")
    return 0


def run(args: argparse.Namespace) -> int:
    import sys

    from app.commands.index import terminal_progress
    from app.io.cluster.ranking import dask_missing
    from app.io.errors import MotionFileError
    from app.io.library import MotionLibrary
    from app.experiments.library_evaluation import compare_protocols, queries_from_paths, write_evaluation
    from app.io.placements import read_placements
    from app.io.xsens.trial import load_device_mapping

    from app.io.write_faults import check_output_folder
    if (args.distributed or args.scheduler) and dask_missing():  # said before any data is read or written
        print(f"xmodal: error: {dask_missing()}", file=sys.stderr)
        return 2
    check_output_folder(args.out)  # a read-only or full --out is said before minutes of computing
    progress = terminal_progress(quiet=False)
    sets = tuple(fs for fs in FEATURE_SETS if fs in args.sets)
    if args.benchmark == "neura-reconstruction":
        from app.commands._evaluate_neura import run_neura_benchmark
        return run_neura_benchmark(args, progress)
    if args.benchmark == "reconstruction":
        from app.commands._evaluate_reconstruction import run_reconstruction
        return run_reconstruction(args, progress, _realistic_setup(_walk(args)))
    if args.benchmark and not args.classical:
        return _validated_benchmark(args, progress)
    if args.benchmark:
        library, queries, setup, paper = _benchmark_inputs(args, progress)
    else:
        if not args.queries or args.library is None:
            raise MotionFileError("xmodal evaluate", "give --queries PATH… and --library LIB, "
                                                     "or --benchmark hdm05 --data DIR")
        library = MotionLibrary(args.library)
        mapping = load_device_mapping(args.mapping) if args.mapping else None
        placements = read_placements(args.placements) if args.placements else None
        queries = queries_from_paths(args.queries, library.rate, sets, mapping=mapping, placements=placements,
                                     progress=progress, sensors=args.sensors, level=args.level)
        setup, paper = [f"queries: {len(queries)} from {', '.join(args.queries)}",
                        f"library: {args.library} ({len(library.documents)} documents)"], None
    for name, problem in queries.failed.items():
        print(f"  query skipped {name}: {problem}")
    if args.sensors:
        setup.append(f"sensors compared: {', '.join(args.sensors)} (queries and library)")
    setup += [f"features at {library.rate:g} Hz; ranking distance: DTW, Euclidean local cost, normalization "
              f"{args.normalization!r}, band {args.band if args.band is not None else 'none'}; maximum F-measure "
              f"over the whole ranking (K = all documents); confusion and true matches over the top {args.top}"]
    start = time.perf_counter()
    if args.distributed or args.scheduler:
        from app.io.cluster.ranking import dask_client, distributed_distances
        with dask_client(args.scheduler, workers=args.workers) as client:
            setup.append(f"computed on dask ({args.scheduler or 'LocalCluster'})")
            comparison = compare_protocols(library, queries, sets, band=args.band, normalization=args.normalization,
                                           top=args.top, distances=distributed_distances(client),
                                           sensors=args.sensors)
    else:
        comparison = compare_protocols(library, queries, sets, band=args.band, normalization=args.normalization,
                                       top=args.top, sensors=args.sensors)
    evaluations = comparison.given
    seconds = time.perf_counter() - start
    written = write_evaluation(args.out, evaluations, queries, setup, paper,
                               title="xmodal evaluate" + (f" --benchmark {args.benchmark}" if args.benchmark else ""),
                               comparison=comparison)
    for line in setup:
        print(line)
    for fs, result in evaluations.items():
        per_class = ", ".join(f"{c} {v:.2f} (chance {p:.2f})" for c, v, p in
                              zip(result.query_classes_present, result.class_max_f, result.chance))
        paper_f = "" if comparison.same else f"; paper's protocol {comparison.paper[fs].mean_max_f:.3f}"
        print(f"{fs:>5}: average max F {result.mean_max_f:.3f}{paper_f}; equal class sizes "
              f"{comparison.equal_given[fs].mean_max_f:.3f}; chance {result.mean_chance:.3f}  ({per_class})")
    print(f"distances in {seconds:.2f} s; wrote {len(written)} files to {args.out} (evaluation.md, fig4.png, CSV)")
    return 0
