"""Research code: validation studies, the HDM05 benchmark and protocol, their reports and figures (no Qt).

It may import anything below it (app.core, app.io, app.state); nothing else in app imports it except the
command line (``xmodal evaluate``), which sits above.  The import-linter contracts in pyproject.toml hold both.

Packages and modules
--------------------
validation         : virtual sensors against real data (numbers for docs/validation.md)
hdm05              : the cross-modal HDM05 benchmark, the validated protocol, its report and figures
library_evaluation : a library evaluated against labelled queries (``xmodal evaluate``, Fig. 4 files)
neura_walk         : the real Neura Sparse walk as residuals and as a query
reconstruction     : full-body reconstruction from five units, evaluated leave one actor out
"""
