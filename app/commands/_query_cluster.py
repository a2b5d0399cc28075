"""``xmodal query --scheduler ADDR | --distributed | --workers N``: the library searched in resident shards."""

from __future__ import annotations

import argparse
from contextlib import contextmanager


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """--scheduler, --distributed, --workers (the same words as ``xmodal evaluate``)."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="search the library in shards resident on this dask scheduler's workers "
                             "(tcp://host:8786; each worker reads the library folder at the same path)")
    parser.add_argument("--distributed", action="store_true",
                        help="search the library in shards on a dask LocalCluster (one worker per core)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="with --distributed: workers of the LocalCluster (default: one per core)")


def cluster_wanted(args: argparse.Namespace) -> bool:
    return bool(args.scheduler or args.distributed or args.workers)


@contextmanager
def resident_shards(args: argparse.Namespace, feature_set: str):
    """A :class:`app.io.cluster.shards.ResidentLibrary` of ``args.library`` on the cluster the arguments name;
    a cluster problem becomes one :class:`MotionFileError` line."""
    from app.io.cluster.ranking import dask_client, dask_missing
    from app.io.cluster.shards import ResidentLibrary, ShardError
    from app.io.errors import MotionFileError

    if dask_missing():
        raise MotionFileError(args.scheduler or "--distributed", dask_missing())
    if args.workers is not None and args.workers < 1:
        raise MotionFileError("--workers", f"must be at least 1, not {args.workers}")
    try:
        with dask_client(args.scheduler, workers=args.workers) as client:
            yield ResidentLibrary(client, args.library, feature_set)
    except ShardError as exc:
        raise MotionFileError(args.scheduler or "LocalCluster", str(exc)) from None
    except OSError as exc:  # the scheduler cannot be reached (distributed raises OSError subclasses)
        raise MotionFileError(args.scheduler or "LocalCluster", f"cannot connect: {str(exc).splitlines()[0]}") \
            from None
