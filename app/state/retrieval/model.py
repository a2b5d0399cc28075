"""The retrieval state of one window: the open library, the query, the ranking, the selected hit.

The retrieval panel changes it; the evaluation view, the paired playback and
anything else read it and subscribe to it (events below), so no panel reads
another panel's widgets.  Qt-free: see :mod:`app.state.observable`.

==================  =========================================================
``library``         an :class:`~app.state.retrieval.search.OpenLibrary` was opened (or None: closed)
``query``           the :class:`~app.state.retrieval.query.Query` changed
``ranking``         a new :class:`Results` (or None)
``hit``             the selected hit's document index into the results' collection (or None)
``excerpts``        new :class:`Excerpts` (the best excerpts of long takes for the query), or None
``recording``       the last live recording's folder (str), a possible query
==================  =========================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.state.observable import Observable


@dataclass(frozen=True)
class Results:
    """A ranking of the library for one query and feature set.

    Attributes
    ----------
    feature_set : str
    indices : (K,) int
        Document indices into ``collection`` (best first).
    distances : (K,) float
        DTW distances of the ranked documents.
    collection
        The library's prepared feature collection of ``feature_set`` (records and sequences).
    query_document : int or None
        Index of the query itself in ``collection`` when the query is a library document, else None.
    """

    feature_set: str
    indices: np.ndarray
    distances: np.ndarray
    collection: object
    query_document: int | None = None


@dataclass(frozen=True)
class Excerpts:
    """The best excerpts of the library's takes for one query.

    Attributes
    ----------
    hits : tuple
        :class:`~app.state.retrieval.excerpts.ExcerptHit`, best first.
    collection
        The feature collection the hits index (the chosen feature set may change since).
    """

    hits: tuple
    collection: object


class RetrievalState(Observable):
    """Library, query, results and selected hit of one window (changed on the GUI thread)."""

    def __init__(self):
        super().__init__()
        self.library = None
        self.query = None
        self.results: Results | None = None
        self.hit: int | None = None
        self.excerpts: Excerpts | None = None
        self.last_recording: str | None = None

    def set_library(self, library) -> None:
        """A newly opened library: the query (at the old library's rate) and the results are dropped."""
        self.library = library
        self.query, self.results, self.hit, self.excerpts = None, None, None, None
        self.notify("library", library)
        self.notify("query", None)
        self.notify("ranking", None)
        self.notify("excerpts", None)

    def set_query(self, query) -> None:
        if query is not self.query:
            self.query = query
            self.notify("query", query)

    def set_results(self, results: Results | None) -> None:
        self.results, self.hit = results, None
        self.notify("ranking", results)

    def select_hit(self, document_index: int | None) -> None:
        if document_index != self.hit:
            self.hit = document_index
            self.notify("hit", document_index)

    def set_excerpts(self, excerpts: Excerpts | None) -> None:
        self.excerpts = excerpts
        self.notify("excerpts", excerpts)

    def set_last_recording(self, folder: str | None) -> None:
        self.last_recording = None if folder is None else str(folder)
        self.notify("recording", self.last_recording)
