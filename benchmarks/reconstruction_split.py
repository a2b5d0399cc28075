"""The reconstruction's tuning split, loaded once for the scripts that use it (settings search, per-frame cost).

Knowledge base actors :data:`TRAIN`, held-out actor :data:`HELD` (docs/reconstruction.md, "Choosing the
settings"); actors mm and tr take no part.  :data:`FOLDS` adds the other two training folds (each training
actor held out once against the other two), to check that a choice holds on more than one held-out actor.
Input: the realistic simulated units of ``xmodal evaluate --errors realistic`` (seed 0), cached beside the
evaluation's knowledge base.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TRAIN, HELD = ("bd", "bk"), "dg"
FOLDS = {"dg": (TRAIN, HELD), "bk": (("bd", "dg"), "bk"), "bd": (("bk", "dg"), "bd")}  # held-out actor: fold
#: The training actors: every fold of the settings search draws from these only (mm and tr never take part).
TRAINING_ACTORS = ("bd", "bk", "dg")


def parse_fold(text: str) -> tuple[tuple[str, ...], str]:
    """``"bd,dg:bk"`` -> (knowledge-base actors, held-out actor); only :data:`TRAINING_ACTORS`, disjoint.

    Raises
    ------
    ValueError
        With one line naming the problem (the caller exits 2 with it).
    """
    if text.strip() in FOLDS:  # the shorthand: the held-out training actor against the other two
        return FOLDS[text.strip()]
    train, sep, held = text.partition(":")
    kb = tuple(a.strip() for a in train.split(",") if a.strip())
    held = held.strip()
    if not sep or not kb or not held:
        raise ValueError(f"--fold {text!r}: give KB,ACTORS:HELD (e.g. bd,dg:bk) or one of {', '.join(FOLDS)}")
    if any(a not in TRAINING_ACTORS for a in kb + (held,)):
        raise ValueError(f"--fold {text!r}: only the training actors {', '.join(TRAINING_ACTORS)} may take part")
    if held in kb:
        raise ValueError(f"--fold {text!r}: the held-out actor {held} is in the knowledge base")
    return kb, held


@dataclass(frozen=True)
class TuningSplit:
    """Every HDM05 cut motion with its knowledge base and simulated units.

    Attributes
    ----------
    paths : list of Path
        The cut AMC files, sorted (the knowledge base's motion order).
    kb : KnowledgeBase
        Of every motion (100 Hz); take the training actors' part with :meth:`KnowledgeBase.subset`.
    queries : list of (names, acc (n, s, 3) m/s², quat (n, s, 4))
        Per motion its simulated units.
    actors : ndarray of str, shape (motions,)
    """

    paths: list
    kb: object
    queries: list
    actors: np.ndarray

    def held_out(self, held: str = HELD) -> list[int]:
        """The motions of actor ``held`` (default :data:`HELD`), in order."""
        return [i for i in range(len(self.paths)) if self.actors[i] == held]


def load_tuning_split(data: Path) -> TuningSplit:
    """The split of the HDM05 folder ``data`` (its ``cut_amc`` and ``asf``), from the user cache when built before."""
    from app.commands.evaluate import _realistic_setup, _walk
    from app.experiments.reconstruction.queries import simulated_units
    from app.io.reconstruction_store import cached_knowledge_base
    from app.paths import cache_dir

    paths = sorted((Path(data) / "cut_amc").rglob("HDM_*_*_*_120.amc"))
    cache = cache_dir() / "reconstruction"
    kb = cached_knowledge_base(paths, cache, 100.0)
    setup = _realistic_setup(_walk(argparse.Namespace(walk=None, data=Path(data))))
    queries = simulated_units(paths, setup, 0, cache)
    return TuningSplit(paths, kb, queries, np.array(kb.motion_actors))
