# PyInstaller's own QtGui hook, less Qt's GTK 3 platform theme plugin (libqgtk3.so).
#
# The plugin links libgtk-3, which a bundle must not carry (it belongs to the desktop); PyInstaller then
# bundled the part of the GTK stack it could find on the build machine (cairo, pango, atk, gdk-pixbuf, glib)
# and warned about the rest ("could not resolve libgtk-3.so.0").  On a GNOME desktop the plugin would have
# loaded the system's GTK over the bundle's cairo and glib: a mix of versions.  Without it Qt draws its own
# Fusion style and dialogs (the xdg-desktop-portal theme plugin stays), as it does on a desktop without GTK.
from PyInstaller.utils.hooks.qt import add_qt6_dependencies

hiddenimports, binaries, datas = add_qt6_dependencies(__file__)
binaries = [(src, dest) for src, dest in binaries if not src.endswith("libqgtk3.so")]
