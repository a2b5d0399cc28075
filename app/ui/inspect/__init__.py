"""Panels of the inspect workspace besides the 3D view and the plots: the inspector and the overlay sync."""
