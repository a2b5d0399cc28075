"""Adds the Calibration menu and view to the window and answers the file controller's places requests.

* *Sensor placements…*: rebuild the open file's virtual sensors with another
  placement set (built in or a TOML), see :mod:`.placements_dialog`;
* Xsens exports named by device id opened beside a take: the places remembered
  for that set of device ids are applied, otherwise they are proposed
  (:func:`app.state.calibration.propose_places`, off the GUI thread) and shown
  in :mod:`.places_dialog` to edit; accepted places are remembered;
* *Device places…* reopens that dialog for the shown units;
* *Calibration trial…* reads a separate trial (Xsens folder and its mocap take)
  for the calibration view (:mod:`.panel`).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Qt
from PySide6.QtWidgets import QDockWidget, QFileDialog, QMainWindow

from app.state.calibration import placement_choices, propose_places
from app.state.device_places import load_places, save_places
from app.state.signals import prepare_overlay
from app.ui.calibration.panel import CalibrationPanel
from app.ui.calibration.places_dialog import DevicePlacesDialog
from app.ui.calibration.placements_dialog import PlacementsDialog
from app.ui.workers.tasks import TaskRunner


class PlacesController(QObject):
    """Device places and sensor placements of the window's files (see the module docstring)."""

    def __init__(self, window: QMainWindow, panel: CalibrationPanel):
        super().__init__(window)
        self.window, self.panel = window, panel
        self.session, self.settings, self.files = window.session, window.settings, window.files
        self.tasks = TaskRunner(self)
        self.overlay_tasks = TaskRunner(self)  # its own runner: a trial load must not cancel an overlay
        self.units = None  # (path, recording named by device id, offset) of the units shown or asked about
        self.dialog = None  # the open places or placements dialog
        self.files.places_needed = self.places_needed
        self.session.motionChanged.connect(self._say_why_no_sensors)

    def _say_why_no_sensors(self) -> None:
        """A marker file no placements fit is drawn; a dialog says which markers the placements need."""
        doc = self.session.document
        if doc is not None and doc.notice:
            self.window.show_error(f"{doc.path}: {doc.notice}")

    # -- device places ---------------------------------------------------------------------------
    def remembered(self, device_ids) -> dict | None:
        mapping = load_places(self.settings, device_ids)
        places = self.session.document.sensor_names if self.session.document else ()
        if not isinstance(mapping, dict) or not set(mapping) <= set(device_ids) \
                or not set(mapping.values()) <= set(places) or len(set(mapping.values())) != len(mapping):
            return None
        return mapping

    def places_needed(self, path: str, recording, offset_s) -> None:
        """Units named by device id beside the take: remembered places, or a proposal to edit."""
        self.units = (path, recording, offset_s)
        mapping = self.remembered(recording.names)
        if mapping:
            self._apply(mapping)
            return
        virtual = self.session.document.sensors
        self.tasks.start(lambda _state: propose_places(recording, virtual), on_done=self._ask,
                         on_error=self.window.show_error, what=path)

    def _ask(self, proposal, remembered: bool = False) -> None:
        path, recording, _ = self.units
        self.dialog = DevicePlacesDialog(recording.names, self.session.document.sensor_names, proposal.places,
                                         proposal.costs, proposal.duplicates, remembered, self.window)
        self.dialog.accepted.connect(lambda: self._accepted(self.dialog.mapping()))
        self.dialog.open()

    def edit_places(self) -> None:
        """Reopen the places of the shown units."""
        if self.units is None or self.session.document is None:
            self.window.show_error("open Xsens exports named by device id beside a mocap take first")
            return
        from app.state.calibration import PlacesProposal
        current = self.remembered(self.units[1].names) or {}
        self._ask(PlacesProposal(current, {}, {}), remembered=bool(current))

    def _accepted(self, mapping: dict) -> None:
        save_places(self.settings, self.units[1].names, mapping)
        self._apply(mapping)

    def _apply(self, mapping: dict) -> None:
        """Rename the units by ``mapping`` and draw them; the overlay is prepared off the GUI thread."""
        path, recording, offset_s = self.units
        renamed = recording.renamed(mapping)
        virtual = self.session.document.sensors

        def prepare(_state):
            try:
                return prepare_overlay(renamed, virtual, offset_s), virtual, None
            except ValueError as exc:
                return None, virtual, str(exc)

        def done(prepared) -> None:
            try:  # the controller recomputes it if the shown file changed meanwhile
                self.files.apply_measured(path, renamed, offset_s, prepared)
            except ValueError as exc:
                self.window.show_error(f"{path}: {exc}")
        self.overlay_tasks.start(prepare, on_done=done, on_error=self.window.show_error, what=path)

    # -- placements and calibration trial -------------------------------------------------------
    def choose_placements(self) -> None:
        doc = self.session.document
        if doc is None or doc.is_inertial:
            self.window.show_error("open a mocap file (C3D or AMC) first: placements say where its virtual "
                                   "sensors sit")
            return
        self.dialog = PlacementsDialog(placement_choices(doc.motion), doc.placements.name if doc.placements else "",
                                       getattr(doc.motion, "labels", ()), self.window)
        self.dialog.accepted.connect(lambda: self.use_placements(self.dialog.chosen()))
        self.dialog.open()

    def use_placements(self, placements) -> None:
        """Rebuild the open file's document with ``placements`` (the overlay stays if its places fit)."""
        from app.state.document import document_from_motion
        doc = self.session.document
        new = document_from_motion(doc.path, doc.motion, placements)
        if new.sensors is None:
            self.window.show_error(f"{doc.path}: {new.notice}")
            return
        self.session.set_document(new)

    def choose_trial(self) -> None:
        folder = QFileDialog.getExistingDirectory(self.window, "Calibration trial: Xsens exports")
        if not folder:
            return
        mocap, _ = QFileDialog.getOpenFileName(self.window, "Calibration trial: its mocap take", folder,
                                               "Mocap (*.c3d *.amc);;All files (*)")
        if mocap:
            self.load_trial(folder, mocap)

    def load_trial(self, folder: str, mocap: str) -> None:
        doc = self.session.document
        placements = doc.placements if doc else None
        mapping = self.remembered(self.units[1].names) if self.units else None

        def read(_state):
            from app.io.loader import load_motion, sensors_of
            real = load_motion(folder)
            return (real.renamed(mapping) if mapping else real), sensors_of(load_motion(mocap), placements)
        self.tasks.start(read, on_done=lambda pair: self.panel.set_calibration_trial(*pair, f"{folder} + {mocap}"),
                         on_error=self.window.show_error, what=folder)

    def shutdown(self) -> None:
        self.tasks.shutdown()
        self.overlay_tasks.shutdown()



def install_calibration(window: QMainWindow) -> dict:
    """The Calibration dock and menu; returns ``panel``, ``controller``, ``dock``.

    The dock belongs to the inspect workspace and is tabbed behind the plots (same area), so the
    agreement table gets the full height and the plots stay in front until it is asked for.
    """
    panel = CalibrationPanel(window.session, getattr(window, "plots_range", None))
    dock = window.add_dock("Calibration", panel, Qt.DockWidgetArea.RightDockWidgetArea, ("inspect",))
    plots = window.findChild(QDockWidget, "plots")
    if plots is not None:
        plots.raise_()
    controller = PlacesController(window, panel)
    menu = window.menuBar().addMenu("Cali&bration")
    menu.addAction("Sensor &placements…", controller.choose_placements)
    menu.addAction("&Device places…", controller.edit_places)
    menu.addAction("Calibration &trial…", controller.choose_trial)
    menu.addSeparator()
    menu.addAction(dock.toggleViewAction())
    return {"panel": panel, "controller": controller, "dock": dock}
