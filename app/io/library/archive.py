"""A reproducible long-take archive for excerpt search at scale (built on demand, never committed).

From the real motions in the shared data folder (the HDM05 cut clips, the
HDM05 and CMU full takes) and the demo performer (:mod:`app.core.demo`), the
builder makes ``hours`` of feature sequences at the library rate:

* *long takes* of ``take_minutes`` each: clips drawn at random (seeded),
  each varied in tempo (resampled by 0.8-1.25x) and amplitude (0.9-1.1x) with a
  little sensor-like noise, joined by transitions (a cosine cross-fade of
  0.3-1 s from one clip's last frame to the next clip's first, through a short
  rest), every clip labelled by its class and source file;
* the real full takes themselves, unchanged, labelled ``take``.

The result is a :class:`Archive` (documents, per-document segment tables) and
is cached as one ``.npz`` keyed by the inputs, so a benchmark builds it once.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.core.features.library_rate import LIBRARY_RATE
from app.io.library.extract import file_features


#: Bumped whenever the recipe changes, so a cached archive from an older recipe is not reused.
ARCHIVE_VERSION = 1


@dataclass(frozen=True, eq=False)
class Archive:
    """Documents (T_k, d) float32 at ``rate`` Hz; ``segments[k]``: (start, stop, label, source) rows, frames."""

    documents: list
    names: list
    segments: list
    rate: float

    @property
    def hours(self) -> float:
        return sum(len(d) for d in self.documents) / self.rate / 3600


def source_clips(data: Path, feature_set: str = "a", rate: float = LIBRARY_RATE, demo_seeds=(0, 1, 2)):
    """Labelled clips ``(label, source, features)`` and full takes ``(name, features)`` from the data folder."""
    clips, takes = [], []
    for path in sorted((data / "hdm05" / "cut_amc").glob("*/*.amc")):
        seq = file_features(path, (feature_set,), rate).sequences.get(feature_set)
        if seq is not None and len(seq) >= 8:
            clips.append((path.parent.name, f"hdm05/cut_amc/{path.parent.name}/{path.name}", seq))
    for path in sorted((data / "hdm05" / "c3d").glob("*.c3d")) + sorted((data / "cmu").glob("*.c3d")):
        seq = file_features(path, (feature_set,), rate).sequences.get(feature_set)
        if seq is not None:
            takes.append((f"{path.parent.name}/{path.name}", seq))
    from app.core.demo.generate import generate_demo
    from app.core.features.pipeline import retrieval_features
    for seed in demo_seeds:
        take = generate_demo(seed)
        seq, _ = retrieval_features(take.inertial, feature_set, rate)
        for segment in take.segments:
            a, b = int(segment.start_s * rate), min(len(seq), int(np.ceil(segment.stop_s * rate)))
            if b - a >= 8:
                clips.append((segment.label, f"demo performer seed {seed}", seq[a:b]))
    return clips, takes


def _varied(clip: np.ndarray, rng) -> np.ndarray:
    tempo = rng.uniform(0.8, 1.25)
    n = max(8, int(round(len(clip) / tempo)))
    t = np.linspace(0, len(clip) - 1, n)
    warped = np.stack([np.interp(t, np.arange(len(clip)), clip[:, k]) for k in range(clip.shape[1])], axis=1)
    scale = rng.uniform(0.9, 1.1)
    noise = rng.normal(scale=0.02 * (clip.std() + 1e-6), size=warped.shape)
    return warped * scale + noise


def _transition(a: np.ndarray, b: np.ndarray, frames: int) -> np.ndarray:
    w = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, frames + 2)[1:-1])[:, None]
    return (1 - w) * a[None] + w * b[None]


def compose_take(clips, frames: int, rng, rate: float) -> tuple[np.ndarray, list]:
    """One long take of about ``frames`` frames from random varied clips with transitions."""
    parts, segments, total, last = [], [], 0, None
    while total < frames:
        label, source, clip = clips[int(rng.integers(len(clips)))]
        piece = _varied(np.asarray(clip, dtype=np.float64), rng)
        if last is not None:
            bridge = _transition(last, piece[0], int(rng.uniform(0.3, 1.0) * rate))
            parts.append(bridge)
            total += len(bridge)
        segments.append((total, total + len(piece), label, source))
        parts.append(piece)
        total += len(piece)
        last = piece[-1]
    return np.concatenate(parts).astype(np.float32), segments


def build_archive(data: Path, hours: float = 10.0, take_minutes: float = 10.0, seed: int = 0,
                  feature_set: str = "a", rate: float = LIBRARY_RATE, cache: Path | None = None) -> Archive:
    """The archive (see the module docstring); read from ``cache`` when built before with the same inputs."""
    key = hashlib.sha256(json.dumps([str(Path(data).resolve()), hours, take_minutes, seed, feature_set, rate,
                                     ARCHIVE_VERSION]).encode()).hexdigest()[:16]
    cached = None if cache is None else Path(cache) / f"archive-{key}.npz"
    if cached is not None and cached.is_file():
        with np.load(cached, allow_pickle=False) as z:
            offsets, flat = z["offsets"], z["flat"]  # read once: each z["flat"] reads (and keeps) the whole array
            docs = [flat[a:b] for a, b in zip(offsets[:-1], offsets[1:])]
            meta = json.loads(str(z["meta"]))
        return Archive(docs, meta["names"], [[tuple(s) for s in seg] for seg in meta["segments"]], rate)
    clips, takes = source_clips(Path(data), feature_set, rate)
    rng = np.random.default_rng(seed)
    docs, names, segments = [], [], []
    for name, seq in takes:
        docs.append(np.asarray(seq, dtype=np.float32))
        names.append(name)
        segments.append([(0, len(seq), "take", name)])
    per_take = int(take_minutes * 60 * rate)
    index = 0
    while sum(len(d) for d in docs) < hours * 3600 * rate:
        doc, segs = compose_take(clips, per_take, rng, rate)
        docs.append(doc)
        names.append(f"archive/take_{index:03d}")
        segments.append(segs)
        index += 1
    if cached is not None:
        cached.parent.mkdir(parents=True, exist_ok=True)
        offsets = np.cumsum([0] + [len(d) for d in docs])
        partial = cached.with_suffix(f".{np.random.default_rng().integers(1 << 30)}.partial.npz")
        np.savez(partial, flat=np.concatenate(docs), offsets=offsets,
                 meta=json.dumps({"names": names, "segments": segments}))
        partial.replace(cached)
    return Archive(docs, names, segments, rate)
