# PyInstaller spec for a one-folder build of xmodal (Linux; the same spec works on Windows/macOS).
#
#   python -m pip install -e '.[packaging]'        # or the wheel: pip install 'xmodal-….whl[packaging]'
#   pyinstaller --noconfirm --distpath build/dist --workpath build/work packaging/xmodal.spec
#   build/dist/xmodal/xmodal --smoke-test          # under a display, or xvfb-run -a
#
# .ci/run builds it from the installed wheel and runs --smoke-test and `xmodal info FILE` on the bundle.
#
# What goes in: xmodal's own modules (the subcommands, readers and panels are imported by name at run time,
# so they are listed), the VTK modules the window loads (below: pyvista resolves VTK classes lazily with
# importlib, which PyInstaller cannot follow), the data files as the package app.resources, and the icon.
# What stays out: dask (the [cluster] extra), the benchmark peers, the test tools, other Qt bindings.
# numba's cache goes to the user cache (app/__init__.py sets NUMBA_CACHE_DIR for every entry point),
# because the bundle folder is not writable for users.
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(SPECPATH).resolve().parent
ICONS = ROOT / "resources" / "icons"

# The VTK modules a window session loads (measured: every app module imported, the window opened on the demo
# take and played, then the vtkmodules.* in sys.modules), plus the geometry/legacy-IO filters pyvista's
# PolyData methods and screenshots reach.  Not vtkmodules.all, nor the `vtk` shim (which imports it, and which
# pyvista._vtk names): that is all of VTK, 560 MB.
VTK_MODULES = """
vtkChartsCore vtkCommonColor vtkCommonCore vtkCommonDataModel vtkCommonExecutionModel vtkCommonMath
vtkCommonMisc vtkCommonSystem vtkCommonTransforms vtkFiltersCore vtkFiltersGeneral vtkFiltersGeometry
vtkFiltersExtraction vtkFiltersModeling vtkFiltersPython vtkFiltersSources vtkFiltersHybrid vtkIOCore vtkIOImage
vtkIOLegacy vtkIOXML vtkImagingCore vtkImagingMath vtkImagingSources vtkInteractionStyle vtkInteractionWidgets
vtkParallelCore vtkPythonContext2D vtkRenderingAnnotation vtkRenderingContext2D vtkRenderingContextOpenGL2
vtkRenderingCore vtkRenderingFreeType vtkRenderingHyperTreeGrid vtkRenderingLabel vtkRenderingMatplotlib
vtkRenderingOpenGL2 vtkRenderingUI vtkRenderingVolume vtkRenderingVolumeOpenGL2 vtkViewsContext2D vtkViewsCore
""".split()
VTK_HELPERS = ["vtkmodules.util.data_model", "vtkmodules.util.execution_model", "vtkmodules.util.numpy_support",
               "vtkmodules.util.vtkAlgorithm", "vtkmodules.util.pickle_support",
               "vtkmodules.numpy_interface.dataset_adapter"]


def app_modules() -> list[str]:
    """Every module of the app package, from the source files (subcommands are discovered with pkgutil, the
    window and readers are imported by name at run time, so the import analysis alone would miss them)."""
    names = []
    for path in sorted((ROOT / "app").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if "__pycache__" not in parts and parts[-1] != "__main__":
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


hidden = app_modules() + [f"vtkmodules.{name}" for name in VTK_MODULES] + VTK_HELPERS

a = Analysis(
    [str(ROOT / "packaging" / "xmodal_entry.py")],
    pathex=[str(ROOT)],
    # the data files as the package app.resources, as a wheel installs them (app/paths.py finds them with
    # importlib.resources); the package's __init__ is added to the archive below
    datas=[(str(ROOT / "resources"), "app/resources"), (str(ROOT / "packaging" / "xmodal.desktop"), "."),
           (str(ROOT / "packaging" / "install-desktop-entry.sh"), ".")],
    hiddenimports=hidden,
    hookspath=[str(ROOT / "packaging" / "hooks")],
    # not matplotlib: pyvista.plotting.colors imports it at import time (only its Agg backend is used).
    # numba.np.ufunc.tbbpool: numba's TBB threading layer links libtbb.so.12, which a bundle does not carry
    # (the build warned it could not resolve it); numba then takes the OpenMP layer (omppool, libgomp bundled),
    # the same on every machine instead of depending on whether the user happens to have TBB installed.
    excludes=["numba.np.ufunc.tbbpool",
              "tkinter", "_tkinter", "PyQt5", "PyQt6", "PySide2", "IPython", "jupyter", "notebook", "pytest",
              "hypothesis", "dask", "distributed", "tslearn", "dtaidistance", "sklearn", "pandas", "trame",
              "trame_vtk", "vtk", "vtkmodules.all", "vtkmodules.web", "vtkmodules.qt", "matplotlib.backends.backend_qtagg",
              "matplotlib.backends.backend_tkagg", "matplotlib.backends.backend_webagg", "importlinter",
              "PyInstaller"],
    noarchive=False,
)
# app.resources is a package of the installed distribution (setup.py maps it to resources/); in a checkout it
# has no folder under app/, so the archive gets its __init__ here unless the analysis found an installed one.
if not any(name == "app.resources" for name, *_ in a.pure):
    a.pure.append(("app.resources", str(ROOT / "resources" / "__init__.py"), "PYMODULE"))
# no compiled caches or the icon renderer's inputs twice
a.datas = [entry for entry in a.datas if "__pycache__" not in entry[0]]

pyz = PYZ(a.pure)
# Strip the symbol tables of VTK and llvmlite (a third of VTK's size), Linux only: PyInstaller's own strip=True
# strips everything, which breaks the libraries auditwheel patched (numpy's OpenBLAS: "ELF load command
# address/offset not page-aligned"), and on macOS it would break the signatures.
def stripped(entries):
    if not sys.platform.startswith("linux") or shutil.which("strip") is None:
        return entries
    out = []
    for dest, src, kind in entries:
        name = Path(dest).name
        if kind in ("BINARY", "EXTENSION") and (name.startswith(("libvtk", "vtk")) or name == "libllvmlite.so"):
            copy = Path(workpath) / "stripped" / dest
            if not copy.exists() or copy.stat().st_mtime < Path(src).stat().st_mtime:
                copy.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, copy)
                subprocess.run(["strip", "--strip-unneeded", str(copy)], check=True)
            src = str(copy)
        out.append((dest, src, kind))
    return out


a.binaries = stripped(a.binaries)

exe = EXE(pyz, a.scripts, [], exclude_binaries=True, name="xmodal", console=True, strip=False, upx=False,
          # Windows shows the ICO on the executable, macOS converts the PNG; Linux desktops use the .desktop entry
          icon=str(ICONS / ("xmodal.ico" if sys.platform == "win32" else "xmodal-256.png"))
          if sys.platform in ("win32", "darwin") else None)
coll = COLLECT(exe, a.binaries, a.datas, strip=False, upx=False, name="xmodal")
