"""The 3D view: scene (bodies, floor, triads), camera framing, picking and the Qt widget that hosts them."""
