"""Retrieval settings as data, and the feature sequences a setting compares.

A :class:`RetrievalSettings` says everything that turns the raw feature
matrices of a recording (the paper's v_a, v_â, v_ĝ at the recording's own rate)
into the sequences DTW compares, and how DTW compares them:

* ``sets`` -- one feature set or several stacked side by side (e.g. v_ĝ with
  v_a); ``weights`` scales each set's block;
* ``rate`` -- the common rate in Hz (anti-aliased resampling,
  :func:`app.core.features.library_rate.to_rate`);
* ``standardise`` -- per-dimension z-scores with means and deviations of the
  *training documents* only (:class:`Standardiser`), which makes radians and
  m/s² comparable and weights every dimension equally;
* ``derivative`` -- a time constant τ in seconds (0 = off): ``τ · dx/dt`` is
  appended as extra columns (central differences at ``rate``), so the
  velocity of a feature counts as much as a change of the feature over τ;
* ``sensors`` -- the body places used (a subset of the paper's five: a query or
  library that has fewer sensors);
* ``normalization``, ``band`` -- as in :mod:`app.core.dtw` (``band`` in seconds
  here, so it means the same at every rate);
* ``feedback``, ``feedback_weight`` -- pseudo-relevance feedback
  (:mod:`app.core.retrieval.feedback`): the query's ``feedback`` nearest
  documents re-rank the rest by their own distances, weighted by
  ``feedback_weight`` (0 = off).

Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.core.features.library_rate import to_rate
from app.core.features.sets import feature_names
from app.core.placements import PAPER_SENSORS

SET_TITLES = {"a": "v_a", "ahat": "v_â", "ghat": "v_ĝ"}


@dataclass(frozen=True)
class RetrievalSettings:
    """One point of the settings grid (see the module docstring)."""

    sets: tuple = ("ghat",)
    weights: tuple = (1.0,)
    rate: float = 30.0
    standardise: bool = False
    derivative: float = 0.0
    normalization: str = "none"
    band_s: float | None = None
    sensors: tuple = tuple(PAPER_SENSORS)
    feedback: int = 0
    feedback_weight: float = 0.0

    def __post_init__(self):
        if len(self.weights) != len(self.sets):
            raise ValueError(f"{len(self.sets)} feature sets but {len(self.weights)} weights")
        if self.feedback < 0 or self.feedback_weight < 0 or (self.feedback == 0) != (self.feedback_weight == 0):
            raise ValueError(f"feedback {self.feedback} with weight {self.feedback_weight}: both positive, or both 0")

    @property
    def name(self) -> str:
        """The feature sets as the paper writes them, e.g. ``v_ĝ + 0.5·v_a``."""
        parts = [(f"{w:g}·" if w != 1.0 else "") + SET_TITLES[s] for s, w in zip(self.sets, self.weights)]
        return " + ".join(parts)

    @property
    def band(self) -> int | None:
        """Sakoe-Chiba radius in frames at ``rate``."""
        return None if self.band_s is None else int(round(self.band_s * self.rate))

    def describe(self) -> str:
        """One line for reports."""
        band = "no band" if self.band_s is None else f"band {self.band_s:g} s ({self.band} frames)"
        feedback = (f"feedback from the {self.feedback} nearest × {self.feedback_weight:g}" if self.feedback
                    else "no feedback")
        return (f"{self.name}, {self.rate:g} Hz, {'standardised' if self.standardise else 'raw units'}, "
                f"{'derivative τ = %g s' % self.derivative if self.derivative else 'no derivative'}, "
                f"normalization {self.normalization}, {band}, {feedback}, "
                + ("all five sensors" if tuple(self.sensors) == tuple(PAPER_SENSORS)
                   else f"sensors {', '.join(self.sensors)}"))


def sensor_columns(feature_set: str, sensors, order=PAPER_SENSORS) -> np.ndarray:
    """Column indices of ``sensors`` in a :func:`~app.core.features.pipeline.feature_matrix` of ``order``.

    Raises
    ------
    ValueError
        A sensor is not in ``order``.
    """
    unknown = [s for s in sensors if s not in order]
    if unknown:
        raise ValueError(f"unknown sensor(s) {unknown}; the features hold {list(order)}")
    width = len(feature_names(feature_set, order[:1]))  # 3 for v_a, 2 for the angle sets
    return np.array([list(order).index(s) * width + k for s in sensors for k in range(width)], dtype=np.int64)


@dataclass
class BaseFeatures:
    """The raw feature matrices of one recording, gap-free, at its own rate.

    Attributes
    ----------
    rate : float
        Hz.
    sets : dict of str to (T, d) float
        Feature set -> matrix with the columns of ``order``.
    order : tuple of str
        The sensors (body places) of the columns.
    """

    rate: float
    sets: dict
    order: tuple = tuple(PAPER_SENSORS)
    _resampled: dict = field(default_factory=dict, repr=False)

    def at(self, feature_set: str, rate: float, sensors) -> np.ndarray:
        """(T', d') float64: ``feature_set`` restricted to ``sensors`` at ``rate`` (cached per rate)."""
        key = (feature_set, float(rate))
        if key not in self._resampled:
            self._resampled[key] = to_rate(self.sets[feature_set], self.rate, rate)
        values = self._resampled[key]
        if tuple(sensors) == tuple(self.order):
            return values
        return values[:, sensor_columns(feature_set, sensors, self.order)]


def raw_sequence(base: BaseFeatures, settings: RetrievalSettings) -> np.ndarray:
    """(T, d) float64: the sets stacked at the setting's rate, before standardising and weighting."""
    blocks = [base.at(fs, settings.rate, settings.sensors) for fs in settings.sets]
    n = min(len(b) for b in blocks)
    return np.hstack([b[:n] for b in blocks])


@dataclass(frozen=True)
class Standardiser:
    """Per-dimension scale and weights from training documents; applied to documents and queries alike.

    Attributes
    ----------
    mean, scale : (d,) float
        Subtracted and divided (scale = 1 and mean = 0 when not standardising).
    weights : (d,) float
        Block weight of each column (``settings.weights``), applied after scaling.
    """

    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray

    @classmethod
    def fit(cls, training: list, settings: RetrievalSettings) -> "Standardiser":
        """From the raw sequences (:func:`raw_sequence`) of the training documents."""
        stacked = np.vstack(training)
        d = stacked.shape[1]
        widths = [len(sensor_columns(fs, settings.sensors)) for fs in settings.sets]
        weights = np.repeat(np.asarray(settings.weights, dtype=float), widths)
        if not settings.standardise:
            return cls(np.zeros(d), np.ones(d), weights)
        scale = stacked.std(axis=0)
        scale = np.where(scale > 1e-9, scale, 1.0)  # a constant column carries no information; leave it
        return cls(stacked.mean(axis=0), scale, weights)

    def apply(self, raw: np.ndarray, settings: RetrievalSettings) -> np.ndarray:
        """(T, d) or (T, 2d) float32: scaled, weighted, with the weighted derivative appended if asked."""
        x = (raw - self.mean) / self.scale * self.weights
        if settings.derivative:
            dx = np.gradient(x, axis=0) * settings.rate if len(x) > 1 else np.zeros_like(x)
            x = np.hstack([x, settings.derivative * dx])
        return np.ascontiguousarray(x, dtype=np.float32)


def sequences(bases: list, settings: RetrievalSettings, standardiser: Standardiser) -> list:
    """The DTW inputs of many recordings under one setting."""
    return [standardiser.apply(raw_sequence(b, settings), settings) for b in bases]
