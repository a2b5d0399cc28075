"""Cross-modal retrieval (the paper's Sect. 4), one module per concern.

* :mod:`.features` -- feature sequences at the library rate (gap filling, anti-aliased resampling);
* :mod:`.ranking` -- exact top-k ranking and full distance matrices over :mod:`app.core.dtw`;
* :mod:`.measures` -- confusion, true matches, precision/recall/F per rank, maximum F-measure (pure numpy);
* :mod:`.evaluation` -- :class:`~.evaluation.Evaluation`: the measures of one feature set (Fig. 4);
* :mod:`.simulation` -- simulated MTx queries (mounting, placement, wobble, noise);
* :mod:`.hdm05` -- the HDM05 cross-modal benchmark protocol as data.

Nothing is imported here, so loading :mod:`.features` (the indexer, the window) does not load numba.
"""
