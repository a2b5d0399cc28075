"""Work on a dask.distributed cluster (a LocalCluster or a scheduler; the ``[cluster]`` extra, imported lazily).

Modules
-------
ranking  : the client, all-pairs distance matrices and batch queries split over the workers
excerpts : excerpt search with the documents in shards, one exact search per shard, merged
"""
