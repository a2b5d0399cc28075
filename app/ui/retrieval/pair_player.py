"""Plays a query beside a library document: the one service every view that wants a pair calls.

The retrieval panel (a ranked hit, an excerpt) and the evaluation view (a pair
of a confusion cell) call :meth:`PairPlayer.play` or
:meth:`PairPlayer.play_excerpt` directly; the player aligns the pair off the
GUI thread (:func:`app.state.retrieval.pairs.prepare_pair`,
:func:`app.state.retrieval.excerpts.prepare_excerpt_pair`) in its own task
runner (a newer pair drops an older one's result) and shows it in the paired
view.  Its events are its own signals: ``aligning(text)`` when it starts,
``played(pair)`` when the pair is shown, ``failed(message)``.  A new ranking, new excerpts or another
library clear the paired view (and drop an alignment under way): its pair belonged to the last result.
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal

from app.state.retrieval import excerpts as rx
from app.state.retrieval.pairs import prepare_pair
from app.ui.workers.tasks import TaskRunner


class PairPlayer(QObject):
    """Aligns and shows pairs in ``paired`` (a :class:`~app.ui.retrieval.paired_playback.PairedPlaybackView`).

    Parameters
    ----------
    session
        The window's session: when the query is the shown file, the pair uses the shown document.
    paired
        The paired view, or None (nothing is played).
    retrieval : RetrievalState
        Its open library gives the feature rate (Hz) the pair is aligned at.
    """

    aligning = Signal(str)
    played = Signal(object)  # the PairData shown
    failed = Signal(str)

    def __init__(self, session, paired, retrieval, parent: QObject | None = None):
        super().__init__(parent)
        self.session, self.paired, self.retrieval = session, paired, retrieval
        self.tasks = TaskRunner(self)
        self._unsubscribe = retrieval.subscribe(self._on_retrieval)

    def _on_retrieval(self, event: str, value) -> None:
        if event in ("ranking", "excerpts", "library") and self.paired is not None:
            self.tasks.cancel()
            self.paired.clear()

    @property
    def available(self) -> bool:
        """A paired view and an open library: a pair can be played."""
        return self.paired is not None and self.retrieval.library is not None

    def _shown(self, query):
        doc = self.session.document
        return doc if doc is not None and str(doc.path) == query.name else None

    def play(self, query, record, sequence, feature_set: str) -> None:
        """Align library document ``record`` (its feature ``sequence`` of ``feature_set``) with ``query``, play both."""
        if not self.available:
            return
        self.aligning.emit(f"aligning with {record.name} …")
        shown, rate = self._shown(query), self.retrieval.library.library.rate
        self.tasks.start(lambda _task: prepare_pair(query, shown, query.name, record, sequence, feature_set, rate),
                         on_done=self._on_ready, on_error=self.failed.emit, what=record.path)

    def play_excerpt(self, query, hit, sequence, feature_set: str) -> None:
        """Align ``query`` with excerpt ``hit`` (its document's feature ``sequence``) and play both, the take
        from the excerpt's start."""
        if not self.available:
            return
        self.aligning.emit(f"aligning with {hit.record.name} {hit.start_s:.2f}–{hit.end_s:.2f} s …")
        shown, rate = self._shown(query), self.retrieval.library.library.rate
        self.tasks.start(lambda _task: rx.prepare_excerpt_pair(query, shown, query.name, hit, sequence, feature_set,
                                                               rate),
                         on_done=self._on_ready, on_error=self.failed.emit, what=hit.record.path)

    def _on_ready(self, pair) -> None:
        self.paired.show_pair(pair)
        self.played.emit(pair)

    def shutdown(self) -> None:
        self._unsubscribe()
        self.tasks.shutdown()
