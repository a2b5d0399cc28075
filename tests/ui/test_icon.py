"""The window icon comes from resources/icons (rendered from the SVG) in every size desktops ask for."""

from app.ui.launch import _icon


def test_the_window_icon_has_every_rendered_size(qapp):
    sizes = sorted(s.width() for s in _icon().availableSizes())
    assert sizes == [16, 24, 32, 48, 64, 128, 256]
