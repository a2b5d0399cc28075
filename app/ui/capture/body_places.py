"""The body places part of the capture panel: which connected unit sits where, shown, edited, remembered."""

from __future__ import annotations

from app.io.device_mapping import duplicates_message
from app.state.capture import device as dev
from app.ui.capture.places import PlacesDialog, place_label
from app.state.device_places import save_places


class PlacesMixin:
    """Mixin of :class:`~app.ui.capture.panel.CapturePanel` (its ``session``, ``places``, ``state``, ``form``,
    ``info_text``, ``message``, ``preview``, ``model`` and ``settings``)."""

    def _device_ids(self) -> list[str]:
        return [dev.device_id_text(d) for d in self.session.info.device_ids]

    def _names(self) -> list[str]:
        return [self.places.get(did, did) for did in self._device_ids()]

    def _show_info(self) -> None:
        lines = self.session.info.lines()
        for k, did in enumerate(self._device_ids(), 1):
            lines[k] += f"  → {place_label(self.places.get(did, '(no place)'))}"
        self.info_text.setPlainText("\n".join(lines))

    def edit_places(self) -> None:
        """Open the "Body places…" dialog (window-modal, the preview goes on)."""
        if self.state != "connected":
            return
        dialog = PlacesDialog(self._device_ids(), self.session.info.product_codes, self.places,
                              self.form.out_root, self)
        dialog.accepted.connect(lambda: self.set_places(dialog.mapping()))
        dialog.finished.connect(lambda _r: (setattr(self, "places_dialog", None), dialog.deleteLater()))
        self.places_dialog = dialog
        dialog.open()

    def set_places(self, places: dict[str, str]) -> bool:
        """Use ``places`` (device id -> place) for the preview and the next recordings; remembered for these
        devices.  A place given twice is refused with a message."""
        if self.state != "connected":
            self.message.setText("the body places can change only while connected and not recording")
            return False
        problem = duplicates_message(places)
        if problem:
            self.message.setText(problem)
            return False
        self.places = {did: places[did] for did in self._device_ids() if places.get(did)}
        save_places(self.settings, self._device_ids(), self.places)
        self._show_info()
        self.model.set_sensors(self._names())
        self.preview.set_names(self._names())
        return True
