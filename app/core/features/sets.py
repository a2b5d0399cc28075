"""The paper's three mid-level feature sets (Sect. 3.2-3.4): their keys and column names.

* ``"a"``    -- v_a ∈ R^15, the five local accelerations stacked (eq. 1), m/s²;
* ``"ahat"`` -- v_â ∈ R^10, pitch θ̃ and roll φ̃ of every sensor from the
  normalised acceleration â = a/‖a‖ (eqs. 2-5), radians;
* ``"ghat"`` -- v_ĝ ∈ R^10, pitch θ and roll φ from ĝ = q̄[(0, 0, 1)], the global
  up direction seen in the sensor frame (eqs. 6-9), radians.

Columns are sensor-major: all of s1's columns, then s2's, ... (s1..s5 in the
paper's order :data:`~app.core.placements.PAPER_SENSORS` unless a caller picks
a subset), so a set with D sensors has ``COLUMNS_PER_SENSOR[set] * D`` columns.
"""

from __future__ import annotations

from app.core.placements import PAPER_SENSORS

FEATURE_SETS = {"a": "local accelerations v_a (m/s²)",
                "ahat": "pitch/roll from the normalised acceleration v_â (rad)",
                "ghat": "pitch/roll from the gravity direction v_ĝ (rad)"}
"""Feature-set key -> what its columns hold (with units)."""

COLUMNS_PER_SENSOR = {"a": 3, "ahat": 2, "ghat": 2}
"""Columns each sensor contributes: (x, y, z) m/s², or (pitch, roll) radians."""


def check_feature_set(feature_set: str) -> None:
    """Raise ``ValueError`` naming the choices when ``feature_set`` is not one of :data:`FEATURE_SETS`."""
    if feature_set not in FEATURE_SETS:
        raise ValueError(f"unknown feature set {feature_set!r}; choose one of {sorted(FEATURE_SETS)}")


def feature_names(feature_set: str, order=PAPER_SENSORS) -> list[str]:
    """Column names of a feature sequence, e.g. ``a_hip_x`` or ``theta_tilde_hip``.

    Parameters
    ----------
    feature_set : {"a", "ahat", "ghat"}
    order : sequence of str
        The sensors' body places, in column order.

    Returns
    -------
    list of str
        ``COLUMNS_PER_SENSOR[feature_set] * len(order)`` names.
    """
    check_feature_set(feature_set)
    names = []
    for sensor in order:
        if feature_set == "a":
            names += [f"a_{sensor}_{axis}" for axis in "xyz"]
        elif feature_set == "ahat":
            names += [f"theta_tilde_{sensor}", f"phi_tilde_{sensor}"]
        else:
            names += [f"theta_{sensor}", f"phi_{sensor}"]
    return names
