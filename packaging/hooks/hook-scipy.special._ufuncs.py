# PyInstaller's own hook names scipy.special._cdflib for SciPy >= 1.13; SciPy 1.15 folded it back into
# _ufuncs, so the build warned 'Hidden import "scipy.special._cdflib" not found'.  Only the modules this
# SciPy has.
from importlib.util import find_spec

hiddenimports = [name for name in ("scipy.special._ufuncs_cxx", "scipy.special._cdflib",
                                   "scipy.special._special_ufuncs") if find_spec(name) is not None]
