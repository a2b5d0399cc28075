"""Acclaim skeletons and motions (ASF + AMC: HDM05, CMU).

Modules
-------
asf        : :func:`read_asf`, an ASF file as a :class:`~app.core.skeleton.Skeleton`
amc        : :func:`read_amc`, :func:`load_amc`, :func:`find_skeleton`: AMC motions on their skeleton
amc_values : the numbers of an AMC file parsed into per-bone arrays
text       : line-level reading shared by the ASF and AMC parsers
"""
