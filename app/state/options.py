"""The view options a window remembers (menus, session files, settings), with their defaults."""

from __future__ import annotations

DEFAULT_OPTIONS = {
    "labels": False,      # marker labels in the 3D view
    "follow": False,      # camera follows the body
    "trajectory": True,   # draw the selected marker's trajectory
    "speed": 1.0,         # playback speed, 0.1x .. 4x
    "loop": True,         # playback wraps at the end
}
SPEED_RANGE = (0.1, 4.0)


def checked_option(name: str, value):
    """``value`` as option ``name`` stores it (speed clamped to :data:`SPEED_RANGE`, the rest bool).

    Raises
    ------
    KeyError
        For a name that is not a view option.
    """
    if name not in DEFAULT_OPTIONS:
        raise KeyError(f"unknown view option {name!r}")
    if name == "speed":
        return float(min(max(float(value), SPEED_RANGE[0]), SPEED_RANGE[1]))
    return bool(value)
