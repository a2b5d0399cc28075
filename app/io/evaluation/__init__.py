"""The files of an evaluation: CSV tables, a Markdown summary and the Fig. 4-like PNG.

Written by the window's evaluation view (app.state.retrieval.evaluation) and by ``xmodal evaluate``.

Modules
-------
report : CSV tables and the Markdown summary
figure : the evaluation as one PNG laid out like the paper's Fig. 4 (matplotlib, Agg)
"""
