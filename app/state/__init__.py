"""Application state without Qt: documents, plotted signals, session files, retrieval and capture logic.

Imports app.core and app.io, never Qt (PySide6, pyqtgraph, pyvista, vtk); the Qt layer (app.ui) adapts it.
The import-linter contracts in pyproject.toml enforce this."""
