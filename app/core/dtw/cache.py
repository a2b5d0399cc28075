"""Keep numba's on-disk cache of the DTW kernels consistent with their sources.

numba invalidates a cached function only when *its own* source file changes.
The DTW kernels call each other across modules (``matrix`` inlines
``lanes`` and ``simd``), so after an edit or an upgrade that touches
one module, another module's cache would keep running the old machine code.
:func:`drop_stale_caches` fingerprints every source of the package together with
the numba version and, when the fingerprint differs from the one stored beside
the cache, deletes the DTW cache files so they are rebuilt from the current
sources.  It runs once, when :mod:`app.core.dtw.kernels` (imported first by
every kernel module) is imported.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_SOURCES = Path(__file__).resolve().parent
_STAMP = "dtw-sources.sha256"


def fingerprint() -> str:
    """Hash of every DTW source file and the numba version."""
    digest = hashlib.sha256(numba.__version__.encode())
    for source in sorted(_SOURCES.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()


def cache_folders() -> list[Path]:
    """Where numba keeps this package's cache: ``__pycache__`` beside the
    sources, or, when ``$NUMBA_CACHE_DIR`` is set, the folder numba's
    ``UserProvidedCacheLocator`` derives from it (it exists once something was
    cached; the stamp is written there up front so a later process trusts it)."""
    custom = os.environ.get("NUMBA_CACHE_DIR")
    if custom:
        from numba.core.caching import UserProvidedCacheLocator
        subpath = UserProvidedCacheLocator.get_suitable_cache_subpath(str(_SOURCES / "kernels.py"))
        return [Path(custom) / subpath]
    return [_SOURCES / "__pycache__"]


def drop_stale_caches() -> int:
    """Delete the DTW kernels' cache files if their sources changed; returns how many."""
    try:
        current = fingerprint()
    except OSError:  # sources not readable (frozen build): the build's own cache dir is versioned
        return 0
    removed = 0
    for folder in cache_folders():
        stamp = folder / _STAMP
        try:
            if stamp.read_text() == current:
                continue
        except OSError:
            pass
        for cached in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            try:
                cached.unlink()
                removed += 1
            except OSError:
                pass
        try:
            folder.mkdir(parents=True, exist_ok=True)
            stamp.write_text(current)
        except OSError:  # read-only install: numba cannot cache there either
            pass
    return removed
