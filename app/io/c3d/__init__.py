"""Optical marker recordings in the C3D format.

Modules
-------
file   : :func:`read_c3d` and :func:`write_c3d` (via ezc3d), a file as a :class:`~app.core.motion.MarkerMotion`
binary : the 512-byte header and the parameter section read directly, checked before ezc3d sees the file
params : the parameter section decoded and checked the way ezc3d will read it
labels : marker names, model outputs, subjects and units from the parameters
"""
