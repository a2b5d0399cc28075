"""The HDM05 benchmark with an honest protocol: settings chosen on the database actors, reported once.

:func:`run_protocol` loads the cut motions (:mod:`app.experiments.hdm05.motions`, cached),
runs the leave-one-actor-out validation of :mod:`app.core.retrieval.validation`
on the database actors alone, then evaluates the chosen settings once on the
query actors, beside the classical setting, on the full and on the balanced
database.  :func:`degradation` re-simulates the query actors' queries with
growing sensor errors and evaluates fixed settings (chosen before) on each.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from app.core.features.sets import FEATURE_SETS
from app.core.placements import PAPER_SENSORS
from app.core.retrieval.settings import RetrievalSettings
from app.core.retrieval.simulation import QuerySimulation
from app.core.retrieval.validation import (CLASSICAL, Motions, balanced_subset, choose, equal_size_evaluation,
                                           held_out_evaluation, settings_grid, validate)
from app.experiments.hdm05.motions import CutMotions
from app.io.errors import MotionFileError

EQUAL_DRAWS = 5
"""Draws of the equal-class-size variant (seeds ``[seed, 0..4]``)."""


@dataclass
class ProtocolResult:
    """Everything the report shows.

    Attributes
    ----------
    candidates : list of Candidate
        Every grid setting with its validation scores.
    chosen : dict of str to Candidate
        Per feature-set option (its name) the best, and ``"best"``.
    test : dict of str to Evaluation
        The chosen settings on the query actors (same keys as ``chosen``).
    classical : dict of str to Evaluation
        The paper's setting per single feature set (``"a"``, ``"ahat"``, ``"ghat"``).
    balanced_test, balanced_classical : dict
        The same on the balanced database.
    short_classes : dict of str to int
        Classes with fewer than ten database documents.
    equal_test, equal_classical : dict of str to EqualSizeResult
        The same on databases with every class subsampled to the smallest class's size
        (:func:`~app.core.retrieval.validation.equal_size_evaluation`, averaged over ``EQUAL_DRAWS`` draws).
    """

    database_actors: tuple
    query_actors: tuple
    setup: QuerySimulation
    seed: int
    n_documents: int
    n_queries: int
    candidates: list
    chosen: dict
    test: dict
    classical: dict
    balanced_test: dict = field(default_factory=dict)
    balanced_classical: dict = field(default_factory=dict)
    n_balanced: int = 0
    short_classes: dict = field(default_factory=dict)
    equal_test: dict = field(default_factory=dict)
    equal_classical: dict = field(default_factory=dict)


def classical_settings(feature_set: str, sensors=tuple(PAPER_SENSORS)) -> RetrievalSettings:
    """The paper's setting for one feature set."""
    return replace(CLASSICAL, sets=(feature_set,), sensors=tuple(sensors))


def load_split(motions: CutMotions, database_actors, query_actors, setup: QuerySimulation, seed: int,
               progress=None) -> tuple[Motions, Motions]:
    """Database and query motions of a split (raw features, cached)."""
    known = set(motions.actors.tolist())
    for actor in (*database_actors, *query_actors):
        if actor not in known:
            raise MotionFileError(motions.paths[0].parents[1], f"has no cut motions of actor {actor!r} "
                                                               f"(actors: {', '.join(sorted(known))})")
    if len(set(database_actors)) < 2:
        raise MotionFileError("--database-actors", "leave-one-actor-out validation needs at least two database actors")
    if not query_actors:
        raise MotionFileError("--query-actors", "needs at least one query actor")
    if set(database_actors) & set(query_actors):
        raise MotionFileError("--query-actors", "an actor cannot be both in the database and among the queries")
    out = []
    for actors in (database_actors, query_actors):
        idx = np.flatnonzero(np.isin(motions.actors, list(actors)))
        out.append(Motions(motions.labels[idx], motions.actors[idx], motions.documents(idx, progress),
                           motions.queries(idx, setup, seed, progress)))
    return out[0], out[1]


def run_protocol(motions: CutMotions, database_actors, query_actors, *, setup=QuerySimulation(), seed: int = 0,
                 grid=None, sensors=tuple(PAPER_SENSORS), top: int = 10, progress=None) -> ProtocolResult:
    """Validate on ``database_actors``, choose, then test once on ``query_actors``."""
    database, queries = load_split(motions, database_actors, query_actors, setup, seed, progress)
    grid = settings_grid(sensors) if grid is None else grid
    # The choice sees the database actors' motions only (validate() is given nothing else).
    candidates = validate(grid, database, progress)
    chosen = choose(candidates)
    test = {name: held_out_evaluation(c.settings, database, queries, top) for name, c in chosen.items()}
    classical = {fs: held_out_evaluation(classical_settings(fs, sensors), database, queries, top) for fs in FEATURE_SETS}
    subset, short = balanced_subset(database.labels, database.actors, per_class=10, seed=seed)
    balanced = {name: held_out_evaluation(c.settings, database, queries, top, subset) for name, c in chosen.items()}
    balanced_classical = {fs: held_out_evaluation(classical_settings(fs, sensors), database, queries, top, subset)
                          for fs in FEATURE_SETS}
    equal = {name: equal_size_evaluation(c.settings, database, queries, EQUAL_DRAWS, seed)
             for name, c in chosen.items()}
    equal_classical = {fs: equal_size_evaluation(classical_settings(fs, sensors), database, queries, EQUAL_DRAWS,
                                                 seed) for fs in FEATURE_SETS}
    return ProtocolResult(tuple(database_actors), tuple(query_actors), setup, seed, len(database.labels),
                          len(queries.labels), candidates, chosen, test, classical, balanced, balanced_classical,
                          len(subset), short, equal, equal_classical)


def error_levels(residuals: tuple) -> dict:
    """Kind -> function ``s -> QuerySimulation``; s = 1 is the stated realistic level of that kind."""
    base = dict(angle_deg=0.0, offset_m=0.0)
    kinds = {
        "mounting (±15° at 1)": lambda s: QuerySimulation(angle_deg=15.0 * s, offset_m=0.0, angle_uniform=True),
        "placement along the limb (±5 cm at 1)": lambda s: QuerySimulation(**base, along_m=0.05 * s),
        "soft-tissue wobble (3°, 5 mm RMS at 1)": lambda s: QuerySimulation(**base, wobble_deg=3.0 * s,
                                                                           wobble_m=0.005 * s),
    }
    if residuals:
        kinds["measured residuals (Neura walk, ×1 at 1)"] = lambda s: QuerySimulation(
            **base, residuals=residuals, residual_scale=s)
    kinds["all of them together"] = lambda s: QuerySimulation(
        angle_deg=15.0 * s, angle_uniform=True, offset_m=0.0, along_m=0.05 * s, wobble_deg=3.0 * s,
        wobble_m=0.005 * s, residuals=residuals, residual_scale=s if residuals else 0.0)
    return kinds


def degradation(motions: CutMotions, database_actors, query_actors, settings: dict, *, residuals: tuple = (),
                levels=(0.0, 1.0, 2.0), seed: int = 0, top: int = 10,
                progress=None) -> dict[str, dict[str, list[float]]]:
    """Average max F of fixed ``settings`` (name -> RetrievalSettings) as each sensor error grows.

    Returns
    -------
    dict
        Error kind -> setting name -> averaged maximum F-measure per level (``levels``).
        Level 0 of every kind is the MTx data-sheet noise alone.
    """
    db_idx = np.flatnonzero(np.isin(motions.actors, list(database_actors)))
    q_idx = np.flatnonzero(np.isin(motions.actors, list(query_actors)))
    database = Motions(motions.labels[db_idx], motions.actors[db_idx], motions.documents(db_idx), [])
    out: dict = {}
    for kind, setup_at in error_levels(residuals).items():
        out[kind] = {name: [] for name in settings}
        for level in levels:
            queries = Motions(motions.labels[q_idx], motions.actors[q_idx], [],
                              motions.queries(q_idx, setup_at(level), seed, progress))
            for name, s in settings.items():
                out[kind][name].append(held_out_evaluation(s, database, queries, top).mean_max_f)
    return out

