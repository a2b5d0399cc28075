"""Adds the Reconstruction menu and the live reconstruction to the window.

*Choose library…* picks a folder of skeleton motions (ASF/AMC) whose knowledge
base the connected device's body is reconstructed from (remembered in the
settings); *No reconstruction* forgets it (the capture preview's reference
figure is shown again).  *True body* draws the body of a motion file that
drives the device (the demo device performing an AMC, a replayed AMC) beside or
over the reconstruction, or hides it.  The status line of the reconstruction
goes to the window's status bar; the body itself is drawn in the 3D view
(:mod:`app.ui.view3d.reconstruction_layer`).
"""

from __future__ import annotations

from PySide6.QtGui import QActionGroup
from PySide6.QtWidgets import QFileDialog, QMainWindow

from app.state.capture.reconstruction import ReconstructionState
from app.ui.reconstruction.live import LiveReconstruction


def install_reconstruction(window: QMainWindow) -> LiveReconstruction:
    """The window's :class:`LiveReconstruction` and its menu."""
    state = ReconstructionState()
    window.reconstruction_state = state
    live = LiveReconstruction(window.capture_state, state, window.view3d, getattr(window, "settings", None), window)
    status = window.statusBar()
    state.subscribe(lambda event, value: status.showMessage(value, 8000) if event == "status" else None)

    def choose() -> None:
        folder = QFileDialog.getExistingDirectory(window, "Reconstruction library: a folder of ASF/AMC motions",
                                                  state.library or "")
        if folder:
            live.choose_library(folder)

    menu = window.menuBar().addMenu("Reco&nstruction")
    menu.addAction("Choose &library…", choose)
    menu.addAction("&No reconstruction", lambda: live.choose_library(None))
    truth = menu.addMenu("&True body (when a motion file drives the device)")
    group = QActionGroup(truth)
    for mode, label in (("beside", "&Beside the reconstruction"), ("over", "&Over the reconstruction"),
                        ("off", "&Hidden")):
        action = truth.addAction(label, lambda m=mode: state.set_truth_mode(m))
        action.setCheckable(True)
        action.setChecked(mode == state.truth_mode)
        group.addAction(action)
    return live
