"""``xmodal query --scheduler ADDR | --distributed | --workers N``: the library searched in resident shards."""

from __future__ import annotations

import argparse


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """--scheduler, --distributed, --workers (the same words as ``xmodal evaluate``)."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="search the library in shards resident on this dask scheduler's workers "
                             "(tcp://host:8786; each worker reads the library folder at the same path)")
    parser.add_argument("--distributed", action="store_true",
                        help="search the library in shards on a dask LocalCluster (one worker per core)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="with --distributed: workers of the LocalCluster (default: one per core)")
