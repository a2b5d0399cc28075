#!/usr/bin/env bash
# Install xmodal's desktop entry and icon for the current user (Linux, freedesktop.org menus):
#   bash packaging/install-desktop-entry.sh [XMODAL_COMMAND]
# XMODAL_COMMAND is what the menu runs (default: the `xmodal` found on PATH, e.g. .venv/bin/xmodal or the
# frozen bundle's build/dist/xmodal/xmodal).  Works from a checkout (packaging/) and from a frozen bundle, which
# holds this script, the entry and the icons in its _internal/ folder.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
command="${1:-$(command -v xmodal || true)}"
[ -n "$command" ] || { echo "install-desktop-entry: no xmodal on PATH; give its path" >&2; exit 2; }
command="$(cd "$(dirname "$command")" && pwd)/$(basename "$command")"
icons=""
for candidate in "$here/../resources/icons" "$here/app/resources/icons"; do  # checkout, bundle (_internal/)
  [ -f "$candidate/xmodal.svg" ] && icons="$candidate" && break
done
[ -n "$icons" ] || { echo "install-desktop-entry: resources/icons not found beside $here" >&2; exit 2; }
entry="$here/xmodal.desktop"
data="${XDG_DATA_HOME:-$HOME/.local/share}"
for png in "$icons"/xmodal-*.png; do
  size="${png##*-}"; size="${size%.png}"
  install -Dm644 "$png" "$data/icons/hicolor/${size}x${size}/apps/xmodal.png"
done
install -Dm644 "$icons/xmodal.svg" "$data/icons/hicolor/scalable/apps/xmodal.svg"
mkdir -p "$data/applications"
sed -e "s|^Exec=.*|Exec=\"$command\" %f|" -e "s|^TryExec=.*|TryExec=$command|" "$entry" \
  > "$data/applications/xmodal.desktop"
command -v update-desktop-database >/dev/null && update-desktop-database -q "$data/applications" || true
echo "installed $data/applications/xmodal.desktop (runs $command) and the icon in $data/icons/hicolor"
