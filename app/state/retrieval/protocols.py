"""The validated protocol on the open library, beside the paper's (the window's evaluation view).

The paper's protocol ranks with plain DTW on the raw features (accumulated
cost, no band, no standardisation, no feedback).  The validated one chooses,
per feature set, the setting of the quick grid
(:func:`app.core.retrieval.validation.quick_grid`: standardisation on/off,
accumulated or ``n_plus_m`` cost, feedback off or from the nearest document)
by leave-one-actor-out among the *database* actors only (every actor that is
not a query actor), then evaluates it once on the query actors -- the
protocol of ``xmodal evaluate --benchmark hdm05``, here with the library's
own documents as queries.  It needs at least two database actors; with fewer,
:attr:`ValidatedProtocol.note` says so and nothing is chosen.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.core.retrieval.settings import BaseFeatures
from app.core.retrieval.validation import Motions, choose, equal_size_evaluation, held_out_evaluation, quick_grid, \
    validate

#: Draws of the equal-class-size variant (the same as the benchmark's).
EQUAL_DRAWS = 5


@dataclass(frozen=True, eq=False)
class ValidatedProtocol:
    """Per feature set the chosen setting, its validation score, its test and equal-size evaluations.

    Attributes
    ----------
    settings : dict of str to RetrievalSettings
    scores : dict of str to float
        Validation score (mean over the held-out database actors).
    test : dict of str to Evaluation
        The chosen setting on the query actors.
    equal : dict of str to EqualSizeResult
        The same with every class subsampled to the smallest class's size.
    note : str
        Why nothing was validated ("" when it was).
    """

    settings: dict = field(default_factory=dict)
    scores: dict = field(default_factory=dict)
    test: dict = field(default_factory=dict)
    equal: dict = field(default_factory=dict)
    note: str = ""


def _motions(collections: dict, keep) -> Motions:
    """The records ``keep`` (ids present in every collection) as clean documents, also their own queries."""
    first = next(iter(collections.values()))
    by_id = {fs: {r.id: np.asarray(s, dtype=np.float64) for r, s in zip(c.records, c.sequences)}
             for fs, c in collections.items()}
    records = [r for r in first.records if r.id in keep]
    bases = [BaseFeatures(float(first.rate), {fs: by_id[fs][r.id] for fs in collections}) for r in records]
    return Motions(np.array([r.label for r in records]), np.array([r.actor for r in records]), bases, bases)


def validate_library(collections: dict, query_actors, progress=None) -> ValidatedProtocol:
    """Choose per feature set on the database actors of the library, test once on ``query_actors``."""
    ids = set.intersection(*({r.id for r in c.records} for c in collections.values()))
    first = next(iter(collections.values()))
    query_ids = {r.id for r in first.records if r.id in ids and r.actor in query_actors}
    database = _motions(collections, ids - query_ids)
    queries = _motions(collections, query_ids)
    actors = sorted(set(database.actors.tolist()))
    if len(actors) < 2:
        return ValidatedProtocol(note=f"validation needs two or more database actors (not query actors); "
                                      f"the library has {', '.join(actors) or 'none'}")
    grid = [s for s in quick_grid() if s.sets[0] in collections]
    chosen = {name: c for name, c in choose(validate(grid, database, progress)).items() if name != "best"}
    by_set = {c.settings.sets[0]: c for c in chosen.values()}
    return ValidatedProtocol(
        {fs: c.settings for fs, c in by_set.items()}, {fs: c.score for fs, c in by_set.items()},
        {fs: held_out_evaluation(c.settings, database, queries) for fs, c in by_set.items()},
        {fs: equal_size_evaluation(c.settings, database, queries, EQUAL_DRAWS) for fs, c in by_set.items()})
