"""The paper's mid-level features (Sect. 3.2-3.4), one computation per concept.

Modules (import from them; this package re-exports nothing):

sets         : the three feature sets v_a, v_â, v_ĝ, their column names and units
pitch_roll   : â, ĝ and their pitch/roll -- the only place the formula is written
pipeline     : per-sample features of D sensors, a recording's feature matrix,
               gap filling, the library sequence of a whole recording (zero phase)
library_rate : the library's rate (30 Hz) and the one anti-aliasing low-pass design
stream       : the same pipeline causally, for live device samples
extraction   : every set a recording supports, with the reasons for those it does not
"""
