"""The excerpt search's threshold shared between the shards of one query while they scan.

Every pick a shard publishes is a pick of the single-process greedy choice, and
shards hold disjoint documents, so the k-th smallest cost of the union of the
published picks bounds the global k-th cost from above: a shard may lower its
threshold to it and still find every hit of the exact merge
(:mod:`app.io.cluster.resident`).  The shards' seeds (ends kept apart, costs
of real paths: :mod:`app.core.dtw.excerpt.seed`) are kept apart over disjoint
documents too, so the k-th smallest of their union is another such bound; the
two pools are not mixed (one's end may be the other's pick, counted twice).
The exchange goes through one dask
``Variable`` per shard that lives as long as the client's library: the client
publishes them empty once when it opens the library, each value carries its
query's id, so a shard ignores what a peer published for an earlier query and
the client sets up nothing per query.
"""

from __future__ import annotations

import threading

import numpy as np

from app.core.dtw.excerpt.threads import pooled_bound


class SharedTau:
    """The threshold exchange of one query between shards (see the module docstring).

    A background thread publishes this shard's pick costs and reads its peers' every ``period`` seconds
    (the scan kernels release the GIL), so the scan never waits for the scheduler: after each document it
    takes whatever bound has arrived.
    """

    def __init__(self, channel: str | None, shard: int, shards: int, k: int, query_id: str = "",
                 period: float = 0.01):
        self.k, self.period, self.costs, self.seed_costs, self.tau = k, period, [], [], np.inf
        self.query_id = query_id
        self._stop, self._thread = threading.Event(), None
        if channel is None or shards < 2:
            return
        from distributed import Variable, get_client

        client = get_client()
        self._mine = Variable(f"{channel}-{shard}", client=client)
        self._peers = [Variable(f"{channel}-{i}", client=client) for i in range(shards) if i != shard]
        self._thread = threading.Thread(target=self._exchange, name=f"{channel}-{shard}", daemon=True)
        self._thread.start()

    def _exchange(self) -> None:
        last = None
        try:
            while not self._stop.wait(self.period):
                mine = (self.costs, self.seed_costs)  # replaced, never mutated, by the scan: consistent lists
                if mine != last:
                    self._mine.set([self.query_id, mine[0], mine[1]])
                    last = mine
                picks, seeds = list(mine[0]), list(mine[1])
                for peer in self._peers:  # published empty when the client opened the library: never waits
                    value = peer.get()
                    if len(value) == 3 and value[0] == self.query_id:
                        picks += value[1]
                        seeds += value[2]
                for pool in (picks, seeds):  # picks and seeds bound apart: a seed's end may be another's pick
                    self.tau = pooled_bound([pool], self.k, self.tau)
        except Exception:  # noqa: BLE001 -- the exchange only speeds the scan up; without it a shard keeps its tau
            return

    def seeds(self, costs: list[float]) -> None:
        """Hand over the costs of this shard's seed (:func:`app.core.dtw.excerpt.seed.seed_tau`) to publish."""
        self.seed_costs = list(costs)

    def bound(self, costs: list[float], tau: float) -> float:
        """Hand over ``costs`` (this shard's pick costs) to publish; ``tau`` lowered by what the peers sent."""
        self.costs = list(costs)
        return min(tau, self.tau)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

