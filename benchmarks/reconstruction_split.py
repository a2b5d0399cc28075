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


#: The realistic simulation's error kinds, each switchable alone for the diagnostic ``--errors`` of the tuning script.
ERROR_KINDS = ("mounting", "placement", "wobble", "residuals", "noise")


def partial_setup(data: Path, kinds: tuple[str, ...]):
    """The realistic setup of ``xmodal evaluate --errors realistic`` with only the error ``kinds`` kept.

    ``mounting``: the rotation uniform in ±15° about a random axis; ``placement``: ±5 cm along the limb;
    ``wobble``: the soft-tissue wobble; ``residuals``: the Neura walk's residuals; ``noise``: the MTx data-sheet
    model (noise, biases, orientation error).  Raises ValueError (one line) on an unknown kind.
    """
    from dataclasses import replace

    from app.commands.evaluate import _realistic_setup, _walk
    from app.core.demo.noise import MtxNoiseModel

    unknown = [k for k in kinds if k not in ERROR_KINDS]
    if unknown:
        raise ValueError(f"--errors {','.join(kinds)}: unknown kind {unknown[0]!r} (give some of {', '.join(ERROR_KINDS)})")
    setup = _realistic_setup(_walk(argparse.Namespace(walk=None, data=Path(data))))
    off = {"mounting": dict(angle_deg=0.0), "placement": dict(along_m=0.0), "wobble": dict(wobble_deg=0.0, wobble_m=0.0),
           "residuals": dict(residual_scale=0.0),
           "noise": dict(noise=MtxNoiseModel(acc_noise_density=0.0, gyr_noise_density_dps=0.0,
                                             mag_noise_density_mgauss=0.0, acc_bias_stability=0.0,
                                             gyr_bias_stability_dps=0.0, mag_bias_stability_mgauss=0.0,
                                             static_roll_pitch_deg=0.0, static_heading_deg=0.0,
                                             dynamic_rms_deg=0.0))}
    for kind in ERROR_KINDS:
        if kind not in kinds:
            setup = replace(setup, **off[kind])
    return setup


def simulated_subset(paths: list, indices: list[int], setup, seed: int = 0) -> dict:
    """Motion index -> (names, acc, quat) of its simulated units under ``setup`` (not cached: a diagnostic).

    Motion ``i`` draws from ``SeedSequence([seed, i])`` as in
    :func:`app.experiments.reconstruction.queries.simulated_units`, so with every kind on it is the tuning split's.
    """
    from app.core.retrieval.simulation import simulate_mtx
    from app.io.loader import load_motion, sensors_of

    out = {}
    for i in indices:
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        recording, _ = simulate_mtx(sensors_of(load_motion(paths[i])), rng, setup)
        out[i] = (recording.names, np.stack([t.acc for t in recording.sensors], axis=1),
                  np.stack([t.quat for t in recording.sensors], axis=1))
    return out
