"""The project's data files (marker sets, sensor placements, device mappings, icons).

In the source tree this folder sits beside ``app/``; an installed xmodal (wheel,
editable install, frozen build) holds it as the package ``app.resources``, found
with :mod:`importlib.resources` (see :mod:`app.paths`).  No code lives here.
"""
