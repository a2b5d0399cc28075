"""Biovision BVH motion files (what Blender, MotionBuilder and most animation tools open).

Modules
-------
writer : :func:`write_bvh`, a skeleton motion's dof values as BVH
"""
