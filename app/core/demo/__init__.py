"""Synthetic demo performer: ground truth for tests and the app's built-in demo data.

xmodal ships no real recordings; it opens on a take it generates itself.  A
kinematic body (:mod:`.body`) performs motion classes (:mod:`.motions`) while
wearing the HDM05 41-marker suit (:mod:`.markers`) and five Xsens MTx units
(:mod:`.sensors`) whose measurements are simulated with the MTx data-sheet
noise model (:mod:`.noise`).  Entry points are in :mod:`.generate`.
"""

from app.core.demo.body import BodyModel, make_body
from app.core.demo.generate import (DEMO_SEQUENCE, DemoTake, LabelledSegment, SimulationDetails,
                                    generate_clip, generate_demo, generate_sequence, generate_take)
from app.core.demo.motions import MOTION_CLASSES, make_movement
from app.core.demo.noise import NOISE_FREE, MtxNoiseModel

__all__ = ["BodyModel", "make_body", "DEMO_SEQUENCE", "DemoTake", "LabelledSegment", "SimulationDetails",
           "generate_clip", "generate_demo", "generate_sequence", "generate_take", "MOTION_CLASSES", "make_movement",
           "NOISE_FREE", "MtxNoiseModel"]
