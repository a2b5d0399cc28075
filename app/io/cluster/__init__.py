"""Work on a dask.distributed cluster (a LocalCluster or a scheduler; the ``[cluster]`` extra, imported lazily).

Modules
-------
ranking  : the client, all-pairs distance matrices and batch queries split over the workers
excerpts : excerpt search with the documents in shards, one exact search per shard, merged
resident : the worker side of resident shards (opened once from the library folder, kept per generation)
shards : the client side: ResidentLibrary, queries that send only the query, merged exactly
tau_exchange : the excerpt threshold shared between the shards of a query while they scan
"""
