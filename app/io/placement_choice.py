"""Which sensor placements fit a marker file: marker-set recognition.

Labs use different marker sets, so a C3D whose labels do not fit the default
HDM05 placements is matched against every built-in marker placement set in
``resources/placements`` (:data:`BUILT_IN_MARKER_SETS`, most specific first):
the first set whose markers the file holds, allowing each set's substitutes
(Plug-in Gait's SACR for LPSI/RPSI), is chosen.  A file that fits none gets a
sentence naming, per set, the markers it lacks, so a user can see what a
placement file would need.
"""

from __future__ import annotations

from functools import lru_cache

from app.core.placements import PlacementSet
from app.io.placements import read_placements
from app.paths import resource

#: Built-in marker placement files, tried in this order; a full-body set comes before its lower-body subset.
BUILT_IN_MARKER_SETS = ("hdm05_markers.toml", "vicon_segments.toml", "plug_in_gait_full_body.toml",
                        "plug_in_gait_lower_body.toml")


@lru_cache(maxsize=1)
def builtin_marker_sets() -> tuple[PlacementSet, ...]:
    """The built-in marker placement sets, in the order they are tried."""
    return tuple(read_placements(resource("placements", name)) for name in BUILT_IN_MARKER_SETS)


def fitting_sets(labels) -> list[PlacementSet]:
    """Built-in sets whose every marker ``labels`` holds (after substitutes), in trial order."""
    return [p for p in builtin_marker_sets() if not p.missing_markers(labels)]


def choose_placements(labels) -> PlacementSet | None:
    """The first built-in set that fits ``labels``, resolved to the file's markers; None if none fits."""
    found = fitting_sets(labels)
    return found[0].for_labels(labels) if found else None


def needs_message(labels, sets=None, shown: int = 6) -> str:
    """A sentence saying which markers each placement set needs that ``labels`` lacks.

    Parameters
    ----------
    labels : sequence of str
        The file's marker names (without subject prefixes).
    sets : sequence of PlacementSet, optional
        Default: the built-in marker sets.
    shown : int
        Missing markers listed per set before "and N more".
    """
    parts = []
    for placements in sets if sets is not None else builtin_marker_sets():
        missing = [f"{m} (or {placements.substitutes[m]})" if m in placements.substitutes else m
                   for m in placements.missing_markers(labels)]
        listed = " ".join(missing[:shown]) + (f" and {len(missing) - shown} more" if len(missing) > shown else "")
        parts.append(f"{placements.name} needs {listed}")
    return ("its markers fit none of the sensor placements (" + "; ".join(parts) +
            "); choose a placement file for this marker set (--placements, or Sensor placements… in the window)")


def chosen_placements(motion) -> PlacementSet | None:
    """The placements :func:`app.io.loader.sensors_of` uses for ``motion`` by default (None for a
    real recording or a marker file that fits no set)."""
    from app.core.motion import MarkerMotion
    from app.core.skeleton import SkeletonMotion
    from app.io.placements import builtin_placements
    if isinstance(motion, MarkerMotion):
        return choose_placements(motion.labels)
    if isinstance(motion, SkeletonMotion):
        return builtin_placements("bones")
    return None
