"""Validation of virtual sensors on real data (``python -m app.experiments.validation.real_data DATA``).

Modules
-------
real_data : markers against bones (HDM05), real Xsens MTw against Vicon (Neura walk), the Markdown report
rates     : why the rates of turn of the Vicon segments and the gyros disagree
frames    : which Vicon axis the leg units' roll follows, two units on one shank, the pelvis unit re-fused
"""
