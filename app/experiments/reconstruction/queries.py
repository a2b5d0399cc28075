"""Simulated MTx units of skeleton motions, as input to the reconstruction evaluation, cached on disk.

Each motion's virtual sensors (the project's bone placements) go through the
project's sensor-error simulation (:func:`app.core.retrieval.simulation.simulate_mtx`:
mounting error, soft-tissue wobble, measured residuals, MTx data-sheet noise,
100 Hz).  Motion ``i`` of the list draws from ``SeedSequence([seed, i])``.
The (T, S, 3) accelerations and (T, S, 4) orientations are cached per file
list, setup and seed (written to a unique temporary file and renamed).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Sequence

import numpy as np

from app.core.retrieval.simulation import QuerySimulation, simulate_mtx
from app.io.atomic import write_npz_atomic
from app.experiments.hdm05.motions import setup_key
from app.io.loader import load_motion, sensors_of
from app.io.reconstruction_store import files_key


def simulated_units(paths: Sequence[Path], setup: QuerySimulation, seed: int, cache: Path,
                    progress=None) -> list[tuple[tuple[str, ...], np.ndarray, np.ndarray]]:
    """Per path: (unit names, (T, S, 3) acc m/s², (T, S, 4) quat) of the simulated units."""
    key = hashlib.sha256(f"{files_key(paths, setup.rate)}-{setup_key(setup)}-{seed}".encode()).hexdigest()[:20]
    path = Path(cache) / f"reconstruction-queries-{key}.npz"
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            names = tuple(str(n) for n in z["names"].tolist())
            return [(names, z[f"acc_{i}"], z[f"quat_{i}"]) for i in range(len(paths))]
    out, arrays = [], {}
    for i, p in enumerate(paths):
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        recording, _ = simulate_mtx(sensors_of(load_motion(p)), rng, setup)
        acc = np.stack([t.acc for t in recording.sensors], axis=1)
        quat = np.stack([t.quat for t in recording.sensors], axis=1)
        out.append((recording.names, acc, quat))
        arrays[f"acc_{i}"], arrays[f"quat_{i}"] = acc, quat
        if progress is not None:
            progress(i + 1, len(paths), f"simulated units: {Path(p).name}")
    arrays["names"] = np.array(out[0][0]) if out else np.array([], dtype=str)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_npz_atomic(path, arrays)
    return out
