"""The body places of the connected units: which one sits where, shown, edited, remembered.

:class:`BodyPlaces` is a part of the capture panel with its collaborators
named: the settings the places are remembered in
(:mod:`app.state.device_places`), the :class:`~app.state.capture.model.CaptureState`
it publishes the sensors' names to (the live preview and the window's plots
follow its ``sensors`` event) and the status box it writes the device text and
problems into.  At Connect the places come from what was last chosen for the
same devices, else the given default (the demo device's wiring or the bus
order); "Body places…" edits them (:class:`~app.ui.capture.places.PlacesDialog`).
"""

from __future__ import annotations

from PySide6.QtWidgets import QWidget

from app.io.device_mapping import duplicates_message, valid_mapping
from app.io.mtx.session import device_id_text
from app.state.capture.machine import allows
from app.state.capture.model import CaptureState
from app.state.device_places import load_places, save_places
from app.ui.capture.places import PlacesDialog, place_label
from app.ui.capture.status import CaptureStatus


class BodyPlaces:
    """Device id -> body place of the connected units.

    Parameters
    ----------
    settings : QSettings
        Where the places of each set of devices are remembered.
    model : CaptureState
        Gets the sensors' names (body places, or device ids without one) in bus order.
    status : CaptureStatus
        Its ``info_text`` shows the devices and their places; its ``message`` the problems.
    dialog_parent : QWidget
        The "Body places…" dialog's parent (window-modal to it).
    """

    def __init__(self, settings, model: CaptureState, status: CaptureStatus, dialog_parent: QWidget):
        self.settings, self.model, self.status, self.dialog_parent = settings, model, status, dialog_parent
        self.info = None  # the connected device's DeviceInfo
        self.places: dict[str, str] = {}
        self.dialog: PlacesDialog | None = None

    def device_ids(self) -> list[str]:
        return [device_id_text(d) for d in self.info.device_ids] if self.info is not None else []

    def names(self) -> list[str]:
        """The units' names in bus order: their places, or their device ids."""
        return [self.places.get(did, did) for did in self.device_ids()]

    def connected(self, info, default: dict[str, str]) -> None:
        """A device ``info`` is connected: its remembered places, else ``default``; shown in the device text."""
        self.info = info
        ids = self.device_ids()
        saved = load_places(self.settings, ids)
        self.places = saved if valid_mapping(saved, ids) else dict(default)
        self._show_info()

    def disconnected(self) -> None:
        if self.dialog is not None:
            self.dialog.reject()
        self.info = None

    def _show_info(self) -> None:
        lines = self.info.lines()
        for k, did in enumerate(self.device_ids(), 1):
            lines[k] += f"  → {place_label(self.places.get(did, '(no place)'))}"
        self.status.info_text.setPlainText("\n".join(lines))

    def edit(self, folder) -> None:
        """Open the "Body places…" dialog (window-modal, the preview goes on); ``folder`` for its files."""
        if not allows(self.model.state, "edit_places"):
            return
        dialog = PlacesDialog(self.device_ids(), self.info.product_codes, self.places, folder, self.dialog_parent)
        dialog.accepted.connect(lambda: self.set_places(dialog.mapping()))
        dialog.finished.connect(lambda _r: (setattr(self, "dialog", None), dialog.deleteLater()))
        self.dialog = dialog
        dialog.open()

    def set_places(self, places: dict[str, str]) -> bool:
        """Use ``places`` (device id -> place) for the preview and the next recordings; remembered for these
        devices.  A place given twice is refused with a message."""
        if not allows(self.model.state, "edit_places"):
            self.status.message.setText("the body places can change only while connected and not recording")
            return False
        problem = duplicates_message(places)
        if problem:
            self.status.message.setText(problem)
            return False
        ids = self.device_ids()
        self.places = {did: places[did] for did in ids if places.get(did)}
        save_places(self.settings, ids, self.places)
        self._show_info()
        self.model.set_sensors(self.names())
        return True
