"""xmodal: cross-modal comparison of human motion data.

Layers (imports point down only): ``app.ui`` (Qt) → ``app.io`` (files and
devices) → ``app.core`` (numpy, scipy, numba).  ``tests/test_layers.py``
enforces that ``app.core`` and ``app.io`` never load Qt.
"""

import os as _os

__version__ = "0.1.0"

if "NUMBA_CACHE_DIR" not in _os.environ:
    # One numba cache for every entry point (window, commands, frozen build, tests), set before numba is
    # imported: beside the sources it would be read-only in a system-wide install and in a frozen bundle.
    from app.paths import cache_root as _cache_root

    _os.environ["NUMBA_CACHE_DIR"] = str(_cache_root() / "numba")
    import sys as _sys

    if "numba" in _sys.modules:
        # numba read its config before us (pytest resolves the numba warning class of its filterwarnings
        # first): without this it would cache beside the sources while the DTW cache stamp watches the
        # folder above, and a stale kernel would survive an edit of a module it inlines
        _sys.modules["numba"].config.CACHE_DIR = _os.environ["NUMBA_CACHE_DIR"]
