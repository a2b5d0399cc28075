"""Adds the capture, retrieval, paired-playback and evaluation panels to a :class:`MainWindow`.

``install_panels(window, session)`` docks them, adds a "Capture" and a
"Retrieval" menu, wires them together (a finished recording becomes the
retrieval panel's "last live recording"; a selected hit plays in the paired
view) and shuts them down before the window closes, so no worker thread or
serial port outlives it.  The main window itself stays composition only.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtWidgets import QDockWidget, QMainWindow

from app.ui.capture.panel import CapturePanel
from app.ui.retrieval.evaluation_view import EvaluationView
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


def _dock(window: QMainWindow, title: str, widget, area: Qt.DockWidgetArea, visible: bool = True) -> QDockWidget:
    dock = QDockWidget(title, window)
    dock.setObjectName(title.lower().replace(" ", "_"))
    dock.setWidget(widget)
    window.addDockWidget(area, dock)
    dock.setVisible(visible)
    return dock


def install_panels(window: QMainWindow, session: Session) -> dict:
    """Create the panels, dock them into ``window`` and add their menus.

    Returns
    -------
    dict
        ``capture``, ``retrieval``, ``paired``, ``evaluation`` (the widgets) and
        ``docks`` (title -> QDockWidget).
    """
    settings = getattr(window, "settings", None)
    out_root = Path(settings.value("capture/folder", str(Path.home() / "xmodal-recordings"))) if settings \
        else Path.home() / "xmodal-recordings"
    open_path = getattr(window, "open_path", None)
    capture = CapturePanel(getattr(window, "view3d", None), open_path, out_root)
    paired = PairedPlaybackView()
    retrieval = RetrievalPanel(session, getattr(window, "plots", None), paired)
    evaluation = EvaluationView(retrieval, paired)
    capture.recordingFinished.connect(retrieval.set_last_recording)
    left, right = Qt.DockWidgetArea.LeftDockWidgetArea, Qt.DockWidgetArea.RightDockWidgetArea
    docks = {"Capture": _dock(window, "Capture", capture, left),
             "Retrieval": _dock(window, "Retrieval", retrieval, left),
             "Paired playback": _dock(window, "Paired playback", paired, Qt.DockWidgetArea.BottomDockWidgetArea,
                                      visible=False),
             "Evaluation": _dock(window, "Evaluation", evaluation, right, visible=False)}
    window.tabifyDockWidget(docks["Capture"], docks["Retrieval"])
    docks["Capture"].raise_()
    retrieval.hitPlayed.connect(lambda: (docks["Paired playback"].show(), docks["Paired playback"].raise_()))
    evaluation.cellPlayed.connect(lambda: (docks["Paired playback"].show(), docks["Paired playback"].raise_()))
    bar = window.menuBar()
    capture_menu = bar.addMenu("&Capture")
    capture_menu.addAction(docks["Capture"].toggleViewAction())
    capture_menu.addAction("&Connect / disconnect", capture._on_connect_clicked)
    capture_menu.addAction("&Record", capture.record)
    capture_menu.addAction("&Stop", capture.stop)
    retrieval_menu = bar.addMenu("&Retrieval")
    for title in ("Retrieval", "Paired playback", "Evaluation"):
        retrieval_menu.addAction(docks[title].toggleViewAction())
    retrieval_menu.addSeparator()
    retrieval_menu.addAction("&Open library…", retrieval.choose_library)
    retrieval_menu.addAction("&Build library from folder…", retrieval.choose_build)
    retrieval_menu.addAction("&Search", retrieval.search)
    panels = [capture, retrieval, evaluation, paired]
    window.installEventFilter(_CloseWatcher(window, panels))
    if settings is not None:
        capture.stateChanged.connect(lambda _s: settings.setValue("capture/folder", str(capture.form.out_root)))
    return {"capture": capture, "retrieval": retrieval, "paired": paired, "evaluation": evaluation,
            "docks": docks}
