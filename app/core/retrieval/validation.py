"""Choosing retrieval settings honestly: leave one actor out, among the database actors only.

The protocol (``xmodal evaluate --benchmark hdm05``):

1. **Validation.** For every setting of a stated grid (:func:`settings_grid`) and
   every database actor A: the simulated queries of A's motions against the
   virtual-sensor documents of the *other* database actors; the score is the
   averaged maximum F-measure (over classes, as Fig. 4 c), then averaged over
   the held-out actors.  The per-dimension standardisation is fitted on the
   documents of that fold only.  :func:`validate` is given the database actors'
   motions and nothing else, so no number of a query actor can reach the choice.
2. **Choice.** Per feature-set option the setting with the best validation score
   (ties: the earlier, i.e. simpler, grid entry), and overall the best option.
3. **Test, once.** The chosen settings against the query actors
   (:func:`held_out_evaluation`), beside the classical setting (the paper's: 30 Hz,
   raw units, no derivative, accumulated cost, no band).

Cheap on two cores: raw features are resampled once per rate
(:class:`~app.core.retrieval.settings.BaseFeatures` caches them); settings that
differ only in ``normalization`` share one DTW run -- ``n_plus_m`` is the
accumulated cost divided by ``n + m`` -- and only ``path_length`` needs its own
kernel (it depends on the optimal path).  Settings that differ only in the
pseudo-relevance feedback (:mod:`app.core.retrieval.feedback`) share those runs
too, plus one document x document matrix per fold.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from app.core.placements import PAPER_SENSORS
from app.core.retrieval.balanced import EqualSizeResult, equal_size_scores
from app.core.retrieval.evaluation import Evaluation, evaluate
from app.core.retrieval.feedback import nearest, with_feedback
from app.core.retrieval.ranking import all_distances
from app.core.retrieval.settings import RetrievalSettings, Standardiser, raw_sequence, sequences

#: Feature-set options of the grid: (sets, weights).  Stacked sets are always standardised.
SET_OPTIONS = ((("a",), (1.0,)), (("ahat",), (1.0,)), (("ghat",), (1.0,)),
               (("ghat", "a"), (1.0, 0.5)), (("ghat", "a"), (1.0, 1.0)),
               (("ahat", "a"), (1.0, 0.5)), (("ahat", "a"), (1.0, 1.0)), (("ghat", "ahat"), (1.0, 1.0)))
RATES = (30.0, 15.0)
DERIVATIVES = (0.0, 0.1)
NORMALIZATIONS = ("none", "n_plus_m", "path_length")
BANDS = (None, 0.5)
#: (m nearest documents, weight w) of the pseudo-relevance feedback; (0, 0) = off.
FEEDBACKS = ((0, 0.0),) + tuple((m, w) for m in (1, 2, 3, 5) for w in (0.5, 1.0, 2.0, 4.0))

CLASSICAL = RetrievalSettings(sets=("ghat",), weights=(1.0,))
"""The paper's setting (per feature set: replace ``sets``)."""


def settings_grid(sensors=tuple(PAPER_SENSORS), set_options=SET_OPTIONS, rates=RATES, derivatives=DERIVATIVES,
                  normalizations=NORMALIZATIONS, bands=BANDS, feedbacks=FEEDBACKS) -> list[RetrievalSettings]:
    """Every combination, simplest first (classical values lead each axis)."""
    grid = []
    for (sets, weights), rate, deriv, band, norm, (m, w) in itertools.product(
            set_options, rates, derivatives, bands, normalizations, feedbacks):
        for standardise in ((True,) if len(sets) > 1 else (False, True)):
            grid.append(RetrievalSettings(sets=sets, weights=weights, rate=rate, standardise=standardise,
                                          derivative=deriv, normalization=norm, band_s=band, sensors=tuple(sensors),
                                          feedback=m, feedback_weight=w))
    return grid


@dataclass(frozen=True)
class Motions:
    """Labelled motions, each as clean virtual-sensor features and as a simulated query.

    Attributes
    ----------
    labels, actors : (N,) str
    documents : list of BaseFeatures
        Virtual sensors (the library side).
    queries : list of BaseFeatures
        Simulated measured sensors of the same motions (the query side).
    """

    labels: np.ndarray
    actors: np.ndarray
    documents: list
    queries: list

    def of_actors(self, actors) -> "Motions":
        keep = np.flatnonzero(np.isin(self.actors, list(actors)))
        return Motions(self.labels[keep], self.actors[keep], [self.documents[i] for i in keep],
                       [self.queries[i] for i in keep])


@dataclass(frozen=True)
class Candidate:
    """A setting and its validation scores (one per held-out database actor, then their mean)."""

    settings: RetrievalSettings
    fold_scores: tuple
    score: float


def _normalised(q_seq, d_seq, band, normalizations) -> dict:
    """Normalization -> (Q, N) distances; one kernel run for none and n_plus_m."""
    out = {}
    if {"none", "n_plus_m"} & set(normalizations):
        cost = all_distances(q_seq, d_seq, band=band, normalization="none")
        out["none"] = cost
        out["n_plus_m"] = cost / (np.array([len(q) for q in q_seq])[:, None] + np.array([len(d) for d in d_seq]))
    if "path_length" in normalizations:
        out["path_length"] = all_distances(q_seq, d_seq, band=band, normalization="path_length")
    return out


def _matrices(settings: RetrievalSettings, docs, queries, normalizations, documents_too: bool = False):
    """Normalization -> (Q, N) distances of one transform and band; with ``documents_too`` also
    normalization -> (N, N) document x document distances (for the feedback), as a second dict."""
    standardiser = Standardiser.fit([raw_sequence(b, settings) for b in docs], settings)
    d_seq, q_seq = sequences(docs, settings, standardiser), sequences(queries, settings, standardiser)
    out = _normalised(q_seq, d_seq, settings.band, normalizations)
    if not documents_too:
        return out
    return out, _normalised(d_seq, d_seq, settings.band, normalizations)


def _scored(member: RetrievalSettings, matrices: dict, doc_matrices: dict | None) -> np.ndarray:
    """The (Q, N) ranking distances of ``member``: its normalization, then its feedback."""
    matrix = matrices[member.normalization]
    if member.feedback:
        matrix = with_feedback(matrix, doc_matrices[member.normalization], member.feedback, member.feedback_weight)
    return matrix


def validate(grid, database: Motions, progress=None) -> list[Candidate]:
    """Leave-one-actor-out scores of every setting of ``grid`` on ``database`` (database actors only)."""
    actors = sorted(set(database.actors.tolist()))
    if len(actors) < 2:
        raise ValueError(f"leave-one-actor-out needs at least two database actors, got {actors}")
    groups: dict = {}
    for settings in grid:  # settings that differ only in normalization or feedback share their DTW runs
        groups.setdefault(replace(settings, normalization="none", feedback=0, feedback_weight=0.0), []).append(settings)
    scores = {s: [] for s in grid}
    for done, (transform, members) in enumerate(groups.items(), start=1):
        norms = sorted({m.normalization for m in members})
        feedback = any(m.feedback for m in members)
        for held_out in actors:
            train = database.of_actors([a for a in actors if a != held_out])
            test = database.of_actors([held_out])
            matrices, doc_matrices = _matrices(transform, train.documents, test.queries, norms, documents_too=True) \
                if feedback else (_matrices(transform, train.documents, test.queries, norms), None)
            for member in members:
                result = evaluate(_scored(member, matrices, doc_matrices), test.labels, train.labels)
                scores[member].append(result.mean_max_f)
        if progress is not None:
            progress(done, len(groups), f"validated {transform.describe()}")
    return [Candidate(s, tuple(scores[s]), float(np.mean(scores[s]))) for s in grid]


def choose(candidates: list[Candidate]) -> dict[str, Candidate]:
    """Best candidate per feature-set option (keyed by its name), and ``"best"`` overall; ties: earliest."""
    out: dict[str, Candidate] = {}
    for c in candidates:
        if c.settings.name not in out or c.score > out[c.settings.name].score:
            out[c.settings.name] = c
    out["best"] = max(out.values(), key=lambda c: c.score)  # max keeps the first of equal scores
    return out


def held_out_matrices(settings: RetrievalSettings, database: Motions, queries: Motions, document_subset=None):
    """The query x document distances (Q, N) of ``settings`` before its feedback, and the document x document
    ones (N, N) the feedback needs (None without feedback); standardised on the documents used."""
    docs = database.documents
    if document_subset is not None:
        docs = [docs[i] for i in document_subset]
    if settings.feedback:
        matrices, doc_matrices = _matrices(settings, docs, queries.queries, [settings.normalization], True)
        return matrices[settings.normalization], doc_matrices[settings.normalization]
    return _matrices(settings, docs, queries.queries, [settings.normalization])[settings.normalization], None


def held_out_evaluation(settings: RetrievalSettings, database: Motions, queries: Motions, top: int = 10,
                        document_subset=None) -> Evaluation:
    """The one evaluation on the query actors: their simulated queries against the database documents.

    ``document_subset`` (indices into ``database``) restricts the library, e.g.
    to the balanced variant; the standardisation is fitted on the documents used.
    """
    labels = database.labels if document_subset is None else database.labels[np.asarray(document_subset)]
    matrix, doc_matrix = held_out_matrices(settings, database, queries, document_subset)
    scored = _scored(settings, {settings.normalization: matrix}, {settings.normalization: doc_matrix})
    return evaluate(scored, queries.labels, labels, top=top)


def equal_size_evaluation(settings: RetrievalSettings, database: Motions, queries: Motions, draws: int = 5,
                          seed: int = 0) -> EqualSizeResult:
    """The balanced variant with equal class sizes (:mod:`app.core.retrieval.balanced`), one DTW run."""
    matrix, doc_matrix = held_out_matrices(settings, database, queries)
    return equal_size_scores(matrix, queries.labels, database.labels, draws, seed, doc_matrix, settings)


def query_distances(settings: RetrievalSettings, docs, query_raw: np.ndarray) -> np.ndarray:
    """(N,) ranking distances of one raw query sequence to ``docs`` under ``settings`` (standardised on
    ``docs``; with feedback, ``settings.feedback`` x N more DTW runs, not the whole document matrix)."""
    standardiser = Standardiser.fit([raw_sequence(b, settings) for b in docs], settings)
    d_seq = sequences(docs, settings, standardiser)
    q_seq = [standardiser.apply(query_raw, settings)]
    dist = _normalised(q_seq, d_seq, settings.band, [settings.normalization])[settings.normalization][0]
    if not settings.feedback:
        return dist
    top = nearest(dist, settings.feedback)[0]
    rows = _normalised([d_seq[i] for i in top], d_seq, settings.band, [settings.normalization])
    return with_feedback(dist, rows[settings.normalization][None], settings.feedback, settings.feedback_weight)


def balanced_subset(labels, actors, per_class: int = 10, seed: int = 0) -> tuple[np.ndarray, dict]:
    """At most ``per_class`` documents per class, drawn round-robin over the actors (random order per actor).

    Returns
    -------
    indices : (n,) int64
        Sorted indices of the kept documents.
    short : dict of str to int
        Classes with fewer than ``per_class`` documents and how many they have (flagged in reports).
    """
    labels, actors = np.asarray(labels), np.asarray(actors)
    rng = np.random.default_rng(seed)
    kept, short = [], {}
    for label in sorted(set(labels.tolist())):
        pools = [list(rng.permutation(np.flatnonzero((labels == label) & (actors == a))))
                 for a in sorted(set(actors[labels == label].tolist()))]
        chosen = []
        while len(chosen) < per_class and any(pools):
            for pool in pools:
                if pool and len(chosen) < per_class:
                    chosen.append(int(pool.pop(0)))
        if len(chosen) < per_class:
            short[label] = len(chosen)
        kept += chosen
    return np.array(sorted(kept), dtype=np.int64), short


def quick_grid(sensors=tuple(PAPER_SENSORS)) -> list[RetrievalSettings]:
    """A small grid for tests and quick looks: single sets, 30 Hz, standardisation and two normalizations."""
    return settings_grid(sensors, set_options=SET_OPTIONS[:3], rates=(30.0,), derivatives=(0.0,),
                         normalizations=("none", "n_plus_m"), bands=(None,), feedbacks=((0, 0.0), (1, 1.0)))
