"""k-nearest-neighbour search over knowledge-base search vectors.

The vectors are first projected onto their leading principal axes (fitted on
the knowledge base): the stacked windows are strongly correlated, and a
kd-tree is fast only in low dimension.  Distances everywhere in the
reconstruction (the OLNG's, the no-similar-motion threshold) are Euclidean in
that projected space, so the search and the lazy successors agree.

Two searchers, chosen by measurement (``benchmarks/bench_reconstruction_knn.py``
and docs/reconstruction.md): scipy's exact :class:`scipy.spatial.cKDTree`
(``kind="kdtree"``, the default) and hnswlib's approximate HNSW graph
(``kind="hnsw"``, only when the optional package ``hnswlib`` is installed).
"""

from __future__ import annotations

import numpy as np


class Projection:
    """Centre and project onto the ``dims`` leading principal axes (all axes when ``dims`` is None)."""

    def __init__(self, vectors: np.ndarray, dims: int | None):
        vectors = np.asarray(vectors, dtype=float)
        self.mean = vectors.mean(axis=0)
        if dims is None or dims >= vectors.shape[1]:
            self.axes = None
        else:
            sample = vectors[:: max(1, len(vectors) // 200000)] - self.mean
            values, vecs = np.linalg.eigh(sample.T @ sample)  # covariance: far cheaper than an SVD of the rows
            self.axes = vecs[:, np.argsort(values)[::-1][:dims]].copy()

    def __call__(self, vectors: np.ndarray) -> np.ndarray:
        centred = np.asarray(vectors, dtype=float) - self.mean
        return centred if self.axes is None else centred @ self.axes


class NeighbourIndex:
    """Nearest knowledge-base rows of a search vector.

    Parameters
    ----------
    vectors : (N, D) float
        Search vectors of every knowledge-base row.
    dims : int or None
        Principal axes kept (None: no projection).
    kind : {"kdtree", "hnsw"}
    hnsw_m, hnsw_ef : int
        HNSW graph degree and search breadth (``kind="hnsw"`` only).
    """

    def __init__(self, vectors: np.ndarray, dims: int | None = 24, kind: str = "kdtree",
                 hnsw_m: int = 16, hnsw_ef: int = 64):
        if kind not in ("kdtree", "hnsw"):
            raise ValueError(f"unknown index kind {kind!r}; use 'kdtree' or 'hnsw'")
        self.kind = kind
        self.project = Projection(vectors, dims)
        self.points = np.ascontiguousarray(self.project(vectors))
        if kind == "kdtree":
            from scipy.spatial import cKDTree
            self._tree = cKDTree(self.points, balanced_tree=False, compact_nodes=False)
        else:
            import hnswlib  # optional: measured against the kd-tree, see the module docstring
            self._tree = hnswlib.Index(space="l2", dim=self.points.shape[1])
            self._tree.init_index(max_elements=len(self.points), ef_construction=100, M=hnsw_m)
            self._tree.add_items(self.points.astype(np.float32), num_threads=1)
            self._tree.set_ef(hnsw_ef)
            self._tree.set_num_threads(1)

    def __len__(self) -> int:
        return len(self.points)

    def query(self, vector: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Distances (k,) ascending and rows (k,) of the ``k`` nearest rows to one (D,) vector."""
        point = self.project(vector[None, :])[0]
        k = min(int(k), len(self.points))
        if self.kind == "kdtree":
            dist, rows = self._tree.query(point, k=k)
            return np.atleast_1d(dist), np.atleast_1d(rows).astype(np.int64)
        rows, sq = self._tree.knn_query(point.astype(np.float32), k=k)
        return np.sqrt(np.maximum(sq[0].astype(float), 0.0)), rows[0].astype(np.int64)

    def distances(self, vector: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(len(rows),) distances of one (D,) vector to the given rows (for the lazy successors)."""
        point = self.project(vector[None, :])[0]
        return np.sqrt(((self.points[rows] - point) ** 2).sum(axis=1))
