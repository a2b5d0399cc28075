"""The chance level of the maximum F-measure, and equal class sizes by subsampling.

A random ranking of N documents, T of them relevant, puts the relevant ones at
T positions drawn uniformly without replacement.  Its maximum F-measure
``max_k 2 h_k / (k + T)`` (h_k relevant among the first k, Sect. 4.2 of the
paper) is a random variable; :func:`chance_max_f` is its expectation, computed
exactly.  It depends on T and N only, so with unequal class sizes every class
has its own floor: a class of 36 of 188 documents scores about 0.32 at random,
one of 9 about 0.10 -- an average over classes mixes those floors.

Exact, not simulated: ``E[M] = sum_j (v_j - v_{j-1}) P(M >= v_j)`` over the
distinct values ``v_j`` that ``F_k`` can take, and ``P(M < v)`` is the
probability that the random walk (k, h_k) never enters a state with
``2h / (k + T) >= v`` -- a dynamic programme over k with the hypergeometric
step probability ``(T - h) / (N - k)``, run for every threshold at once
(for large N * T on a grid of 4096 thresholds instead, low by less than 1/4096).
:func:`simulated_max_f` is the Monte-Carlo estimate the tests compare it with.

Pure numpy.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


MAX_THRESHOLDS = 4096
"""More distinct values of F_k than this (N * T large): thresholds on a uniform grid instead (error < 1/4096)."""


@lru_cache(maxsize=512)
def chance_max_f(relevant: int, documents: int) -> float:
    """Expected maximum F-measure of a uniformly random ranking (exact).

    Parameters
    ----------
    relevant : int
        T, the documents of the query's class (1 <= T <= N).
    documents : int
        N, all documents ranked (K = N: the whole ranking, as the evaluation).
    """
    t, n = int(relevant), int(documents)
    if not 1 <= t <= n:
        raise ValueError(f"need 1 <= relevant <= documents, got T = {t}, N = {n}")
    k = np.arange(1, n + 1)[:, None]
    h = np.arange(t + 1)[None, :]
    f = np.where(h <= np.minimum(k, t), 2.0 * h / (k + t), 0.0)  # (N, T+1): F at state (k, h)
    values = np.unique(f[f > 0])  # the thresholds v_j, ascending
    if len(values) > MAX_THRESHOLDS:  # a large library: a uniform grid, E[M] low by at most 1 / MAX_THRESHOLDS
        values = np.arange(1, MAX_THRESHOLDS + 1) / MAX_THRESHOLDS
    # p[v, h]: probability of being at h after k steps with every F so far below values[v]
    p = np.zeros((len(values), t + 1))
    p[:, 0] = 1.0
    hs = np.arange(t + 1)
    for step in range(n):  # from k = step to k = step + 1
        up = np.clip((t - hs) / (n - step), 0.0, 1.0)  # next document relevant
        moved = p * (1.0 - up)
        moved[:, 1:] += p[:, :-1] * up[:-1]
        allowed = f[step][None, :] < values[:, None]  # states with F >= v leave the "never reached" mass
        p = moved * allowed
    never = p.sum(axis=1)  # P(M < v_j)
    widths = np.diff(np.concatenate([[0.0], values]))
    return float(np.sum(widths * (1.0 - never)))


def simulated_max_f(relevant: int, documents: int, draws: int = 100_000, seed: int = 0) -> tuple[float, float]:
    """Monte-Carlo mean of the random ranking's maximum F-measure and its standard error (fixed seed)."""
    rng = np.random.default_rng(seed)
    t, n = int(relevant), int(documents)
    out = []
    for start in range(0, draws, 10_000):
        m = min(10_000, draws - start)
        relevant_first = np.argsort(rng.random((m, n)), axis=1) < t  # positions of the T relevant documents
        hits = np.cumsum(relevant_first, axis=1)
        out.append((2.0 * hits / (np.arange(1, n + 1) + t)).max(axis=1))
    values = np.concatenate(out)
    return float(values.mean()), float(values.std(ddof=1) / np.sqrt(len(values)))


def class_chance(present, document_classes) -> np.ndarray:
    """(C,) float: the chance level of each query class in ``present`` against ``document_classes``
    (NaN for a class without documents)."""
    document_classes = np.asarray(document_classes)
    n = len(document_classes)
    sizes = [int((document_classes == c).sum()) for c in present]
    return np.array([chance_max_f(s, n) if s else np.nan for s in sizes])


def equal_class_subsets(labels, draws: int = 5, seed: int = 0) -> tuple[list[np.ndarray], int]:
    """``draws`` document subsets with every class subsampled to the smallest class's size.

    Returns
    -------
    subsets : list of (C * T_min,) int64
        Sorted indices into ``labels``; draw d uses ``default_rng([seed, d])``.
    size : int
        T_min, the documents kept per class.
    """
    labels = np.asarray(labels)
    classes = sorted(set(labels.tolist()))
    size = min(int((labels == c).sum()) for c in classes)
    subsets = []
    for d in range(draws):
        rng = np.random.default_rng([seed, d])
        kept = [rng.choice(np.flatnonzero(labels == c), size, replace=False) for c in classes]
        subsets.append(np.sort(np.concatenate(kept)).astype(np.int64))
    return subsets, size
