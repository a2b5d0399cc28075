"""HDM05 cut motions as raw features for the validation protocol, cached on disk.

Loading the 287 AMC files and computing their virtual sensors takes about a
minute and a half on the shared machine, simulating a query set about as long;
the protocol needs the same inputs for every setting it tries and every run.
So the raw feature matrices (gap-free, at the recording's own rate, the columns
of :func:`app.core.features.pipeline.feature_matrix`) are cached per input: one ``.npz``
per kind (``virtual`` or a simulated setup with its seed), keyed by the files'
names, sizes and modification times, the setup and :data:`FORMAT`.  Files are
written to a temporary name and renamed, so an interrupted run leaves no half
cache.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from app.core.features.pipeline import feature_matrix, fill_gaps
from app.core.features.sets import FEATURE_SETS
from app.core.retrieval.settings import BaseFeatures
from app.core.retrieval.simulation import QuerySimulation, simulate_mtx
from app.experiments.hdm05.benchmark import cut_folder
from app.io.atomic import write_npz_atomic
from app.io.library.labels import parse_labels
from app.io.loader import load_motion, sensors_of

FORMAT = 1
"""Bumped whenever what is cached changes meaning."""


def setup_key(setup: QuerySimulation) -> str:
    """A digest of everything that shapes a simulated query (the residual series included)."""
    h = hashlib.sha256(repr((setup.rate, setup.angle_deg, setup.offset_m, setup.noise, setup.angle_uniform,
                             setup.along_m, setup.wobble_deg, setup.wobble_m, setup.wobble_hz,
                             setup.residual_scale)).encode())
    for name, residual in setup.residuals:
        h.update(name.encode())
        h.update(np.ascontiguousarray(residual.rotvec).tobytes())
        h.update(np.ascontiguousarray(residual.acc).tobytes())
    return h.hexdigest()[:20]


class CutMotions:
    """All cut motions of an HDM05 folder: paths, labels, actors, virtual sensors on demand.

    Parameters
    ----------
    data : path
        The HDM05 folder (with ``cut_amc/``) or the cut folder itself.
    cache : path
        Folder for the feature caches.
    """

    def __init__(self, data, cache):
        self.paths = sorted(cut_folder(data).rglob("HDM_*_*_*_120.amc"))
        labels = [parse_labels(p) for p in self.paths]
        self.labels = np.array([lab.label for lab in labels])
        self.actors = np.array([lab.actor for lab in labels])
        self.cache = Path(cache)
        self._virtual: dict[int, object] = {}
        stats = [(p.name, p.stat().st_size, int(p.stat().st_mtime)) for p in self.paths]
        self._files_key = hashlib.sha256(repr((FORMAT, stats)).encode()).hexdigest()[:20]

    def virtual(self, index: int):
        """The virtual sensors of motion ``index`` (kept in memory once loaded)."""
        if index not in self._virtual:
            self._virtual[index] = sensors_of(load_motion(self.paths[index]))
        return self._virtual[index]

    def _cached(self, kind: str, compute, indices, progress) -> list[BaseFeatures]:
        path = self.cache / f"hdm05-{kind}-{self._files_key}.npz"
        wanted = [int(i) for i in indices]
        have: dict[int, BaseFeatures] = {}
        if path.exists():
            with np.load(path) as z:
                for i in wanted:
                    if f"rate_{i}" in z:
                        have[i] = BaseFeatures(float(z[f"rate_{i}"]), {fs: z[f"{fs}_{i}"] for fs in FEATURE_SETS})
        missing = [i for i in wanted if i not in have]
        for n, i in enumerate(missing, start=1):
            have[i] = compute(i)
            if progress is not None:
                progress(n, len(missing), f"{kind}: {self.paths[i].name}")
        if missing:
            self._store(path, have)
        return [have[i] for i in wanted]

    def _store(self, path: Path, new: dict) -> None:
        arrays = {}
        if path.exists():
            with np.load(path) as z:
                arrays = {k: z[k] for k in z.files}
        for i, base in new.items():
            arrays[f"rate_{i}"] = np.array(base.rate)
            arrays.update({f"{fs}_{i}": base.sets[fs] for fs in FEATURE_SETS})
        path.parent.mkdir(parents=True, exist_ok=True)
        write_npz_atomic(path, arrays)

    def documents(self, indices, progress=None) -> list[BaseFeatures]:
        """Raw virtual-sensor features of the motions ``indices`` (the library side)."""
        return self._cached("virtual", lambda i: _base(self.virtual(i)), indices, progress)

    def queries(self, indices, setup: QuerySimulation, seed: int, progress=None) -> list[BaseFeatures]:
        """Raw features of the motions simulated as measured by ``setup``.

        Motion ``i`` draws from ``SeedSequence([seed, i])``, ``i`` its index
        among all cut files, so a query is the same whatever the split.
        """
        def compute(i):
            recording, _ = simulate_mtx(self.virtual(i), np.random.default_rng(np.random.SeedSequence([seed, i])),
                                        setup)
            return _base(recording)
        return self._cached(f"sim-{setup_key(setup)}-s{seed}", compute, indices, progress)


def _base(recording) -> BaseFeatures:
    return BaseFeatures(float(recording.rate), {fs: fill_gaps(feature_matrix(recording, fs))[0]
                                                for fs in FEATURE_SETS})
