"""What the plots show: per plot its key, title, unit and curves (signal field, column, name, colours)."""

from __future__ import annotations

# plot key, title, y label, curves: (signal field, column or None, legend name, colour, Xsens colour);
# the y label is short: longer than the plot is tall at 1280x720 it ran up into the legend above.  The angle
# names say their source (â: acceleration, ĝ: orientation): at the legends' 7 pt the combining tilde of θ̃ / φ̃
# is lost, and "θ̃ measured" read as "θ measured" twice.
PLOTS = (
    ("pitch", "pitch", "°", (("theta_tilde", None, "θ̃ (â)", "#4f8fe8", "#0b2a66"),
                                   ("theta", None, "θ (ĝ)", "#f5a623", "#8a3b00"))),
    ("roll", "roll", "°", (("phi_tilde", None, "φ̃ (â)", "#4f8fe8", "#0b2a66"),
                                 ("phi", None, "φ (ĝ)", "#f5a623", "#8a3b00"))),
    ("acc", "acc.", "m/s²", (("acc", 0, "a_x", "#e36a6a", "#7a0000"),
                                           ("acc", 1, "a_y", "#5cc15c", "#0b5a0b"),
                                           ("acc", 2, "a_z", "#6a7ff0", "#0a1a80"))),
)
