"""The cross-modal HDM05 benchmark and its validated protocol (``xmodal evaluate --benchmark hdm05``).

Modules
-------
benchmark          : files in, a database library and simulated MTx queries out
motions            : the cut motions as raw features, cached on disk
protocol           : settings chosen on the database actors, reported once; the degradation study
protocol_run       : the protocol end to end, files written
protocol_report    : ``protocol.md`` and the CSV tables behind it
degradation_figure : maximum F-measure as each sensor error grows (PNG)
"""
