# The community hook for pyqtgraph, less pyqtgraph.opengl, pyqtgraph.jupyter and the examples.
#
# The window never uses pyqtgraph.opengl (no QOpenGLWidget may be in the window: docs/gui.md), and it needs
# PyOpenGL, which is not installed: collecting it warned "Failed to collect submodules for
# 'pyqtgraph.opengl'" (pyqtgraph.jupyter the same for jupyter_rfb).  The rest is as the community hook:
# data files, the Qt Designer templates that pyqtgraph imports by name, the multiprocess bootstrap, and no
# other Qt binding.
from PyInstaller.utils.hooks import collect_data_files, collect_submodules


def _wanted(name: str) -> bool:
    return not name.startswith(("pyqtgraph.examples", "pyqtgraph.opengl", "pyqtgraph.jupyter"))


datas = [(src, dest) for src, dest in collect_data_files("pyqtgraph", excludes=["**/examples/*"])
         if not {"opengl", "jupyter"} & set(dest.split("/"))]
hiddenimports = [name for name in collect_submodules("pyqtgraph", filter=_wanted) if "Template" in name]
hiddenimports += ["pyqtgraph.multiprocess.bootstrap"]
excludedimports = ["pyqtgraph.opengl", "pyqtgraph.jupyter", "PyQt5", "PyQt6", "PySide2"]
