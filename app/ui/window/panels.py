"""Adds the capture, retrieval, paired-playback and evaluation panels to a :class:`MainWindow`.

``install_panels(window, session)`` docks the capture panel (capture
workspace) and the retrieval panel (retrieve workspace), adds paired playback
and the evaluation as document tabs beside the 3D view (they open there, never
resizing the window), adds a "Capture" and a "Retrieval" menu, wires them
together (a finished recording becomes the retrieval panel's "last live
recording"; a selected hit plays in the paired view) and shuts them down before
the window closes, so no worker thread or serial port outlives it.  Paired
playback and the evaluation take the plots' room while they are in front.  The main
window itself stays composition only.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtWidgets import QMainWindow, QScrollArea

from app.state.retrieval.model import RetrievalState
from app.ui.capture.panel import PANEL_WIDTH_PX, CapturePanel
from app.ui.retrieval.evaluation_view import EvaluationView
from app.ui.retrieval.pair_player import PairPlayer
from app.ui.retrieval.paired_playback import PairedPlaybackView
from app.ui.retrieval.panel import RetrievalPanel
from app.ui.session import Session


class _CloseWatcher(QObject):
    """Shuts the panels down when the window is about to close (before its own closeEvent)."""

    def __init__(self, window: QMainWindow, panels: list):
        super().__init__(window)
        self.panels = panels

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt override
        if event.type() == QEvent.Type.Close:
            for panel in self.panels:
                panel.shutdown()
        return False


def _documents_take_the_plots_room(window: QMainWindow) -> None:
    """While paired playback or the evaluation is the front document, the plots dock is hidden.

    At 1280x720 the retrieval panel and the plots left the documents a third of the width: the
    confusion matrix lost its last classes and the path figure its axis label.  Back on the 3D view the
    plots come back, unless they were hidden by hand before.
    """
    documents = getattr(window, "documents", None)
    docks = getattr(getattr(window, "workspaces", None), "docks", {})
    if documents is None or "plots" not in docks:
        return
    plots_dock, first = docks["plots"][0], documents.widget(0)
    hidden_by_us = []

    def apply(*_args) -> None:
        if documents.currentWidget() is not first:
            if plots_dock.isVisible():
                hidden_by_us[:] = [True]
                plots_dock.hide()
        elif hidden_by_us:
            hidden_by_us.clear()
            plots_dock.show()

    def before_save() -> None:  # a saved arrangement never has the plots hidden by this rule
        if hidden_by_us:
            hidden_by_us.clear()
            plots_dock.show()
    documents.currentChanged.connect(apply)
    window.workspaces.changed.connect(apply)
    window.workspaces.aboutToSave.connect(before_save)


def install_panels(window: QMainWindow, session: Session) -> dict:
    """Create the panels, dock them into ``window`` and add their menus.

    Returns
    -------
    dict
        ``capture``, ``retrieval``, ``paired``, ``evaluation``, ``calibration`` (the widgets), ``player`` (the
        :class:`~app.ui.retrieval.pair_player.PairPlayer` every view plays pairs with), ``places``
        (the calibration's places controller), ``reconstruction`` (the live reconstruction, or None without
        a capture state), ``docks`` (title -> QDockWidget) and ``documents``
        (title -> the document tab's widget).
    """
    settings = getattr(window, "settings", None)
    out_root = Path(settings.value("capture/folder", str(Path.home() / "xmodal-recordings"))) if settings \
        else Path.home() / "xmodal-recordings"
    open_path = getattr(window, "open_path", None)
    state = getattr(window, "retrieval_state", None) or RetrievalState()
    capture = CapturePanel(getattr(window, "view3d", None), open_path, out_root,
                           state=getattr(window, "capture_state", None), retrieval=state)
    paired = PairedPlaybackView()
    player = PairPlayer(session, paired, state, window)  # plays the pairs the retrieval and evaluation ask for
    retrieval = RetrievalPanel(session, state, player, getattr(window, "query_range", None))
    evaluation = EvaluationView(state, player)
    capture.recordingFinished.connect(state.set_last_recording)
    left = Qt.DockWidgetArea.LeftDockWidgetArea
    capture_scroll = QScrollArea()  # a fixed width whatever the panel shows; scrolls when the window is short
    capture_scroll.setWidget(capture)
    capture_scroll.setWidgetResizable(True)
    capture_scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
    capture_scroll.setFixedWidth(PANEL_WIDTH_PX)
    docks = {"Capture": window.add_dock("Capture", capture_scroll, left, ("capture",)),
             "Retrieval": window.add_dock("Retrieval", retrieval, left, ("retrieve",))}
    window.add_document("Paired playback", paired)
    window.add_document("Evaluation", evaluation)

    def show_paired() -> None:
        window.show_document(paired)

    def show_evaluation() -> None:
        window.show_document(evaluation)

    _documents_take_the_plots_room(window)
    retrieval.hitPlayed.connect(show_paired)
    if hasattr(window, "files"):
        retrieval.openAtRequested.connect(window.files.open_at)
    evaluation.cellPlayed.connect(show_paired)
    bar = window.menuBar()
    capture_menu = bar.addMenu("&Capture")
    capture_menu.addAction(docks["Capture"].toggleViewAction())
    capture_menu.addAction("&Connect / disconnect", capture.toggle_connection)
    capture_menu.addAction("&Record", capture.record)
    capture_menu.addAction("&Stop", capture.stop)
    retrieval_menu = bar.addMenu("&Retrieval")
    retrieval_menu.addAction(docks["Retrieval"].toggleViewAction())
    retrieval_menu.addAction("&Paired playback", show_paired)
    retrieval_menu.addAction("&Evaluation", show_evaluation)
    retrieval_menu.addSeparator()
    retrieval_menu.addAction("&Open library…", retrieval.choose_library)
    retrieval_menu.addAction("&Build library from folder…", retrieval.choose_build)
    retrieval_menu.addAction("&Search", retrieval.search)
    retrieval_menu.addAction("Search on a &cluster…", retrieval.cluster_box.choose)
    from app.ui.calibration.install import install_calibration  # sensor placements, device places (issue 11)
    calibration = install_calibration(window)
    panels = [capture, retrieval, evaluation, paired, calibration["panel"], calibration["controller"]]
    reconstruction = None
    if getattr(window, "capture_state", None) is not None and getattr(window, "view3d", None) is not None:
        from app.ui.reconstruction.install import install_reconstruction  # the live body (issue 21)
        reconstruction = install_reconstruction(window)
        panels.append(reconstruction)
    window.installEventFilter(_CloseWatcher(window, panels))
    if settings is not None:
        capture.stateChanged.connect(lambda _s: settings.setValue("capture/folder", str(capture.form.out_root)))
        _remember_library(retrieval, settings)
        _remember_cluster(retrieval.cluster_box, settings)
    docks["Calibration"] = calibration["dock"]
    return {"capture": capture, "retrieval": retrieval, "paired": paired, "player": player, "evaluation": evaluation,
            "calibration": calibration["panel"], "places": calibration["controller"], "docks": docks,
            "reconstruction": reconstruction,
            "documents": {"Paired playback": paired, "Evaluation": evaluation}}


def _remember_library(retrieval, settings) -> None:
    """The library opened last is opened again next session, and the folder dialogs start beside it."""
    box = retrieval.library_box
    folder = settings.value("retrieval/library", "") or ""
    box.last_folder = str(Path(folder).parent) if folder else ""
    retrieval.libraryChanged.connect(lambda: settings.setValue("retrieval/library", str(retrieval.opened.folder))
                                     if retrieval.opened is not None else None)
    if folder and Path(folder).is_dir():
        retrieval.open_library(folder)  # in the background, like Open library…


def _remember_cluster(box, settings) -> None:
    """Where the last session searched (one process, a LocalCluster, a scheduler) is kept; it connects at the
    first search, not at start-up."""
    from app.state.retrieval.cluster import ClusterChoice

    box.set_choice(ClusterChoice.parse(settings.value("retrieval/cluster", "local")), connect=False)
    box.choiceChanged.connect(lambda text: settings.setValue("retrieval/cluster", text))
