"""Keep numba's on-disk cache of the DTW kernels consistent with their sources.

numba invalidates a cached function only when *its own* source file changes.
The DTW kernels call each other across modules (``matrix`` inlines
``lanes`` and ``simd``), so after an edit or an upgrade that touches
one module, another module's cache would keep running the old machine code.
:func:`drop_stale_caches` fingerprints, per module of the package, its source
and the sources of every package module it imports, directly or not (read from
the import statements), together with the numba version; the cache files of a
module whose fingerprint differs from the one stored beside the cache are
deleted, so they are rebuilt from the current sources.  An edit then costs
the compile of the kernels that can see it, not of all of them: after an edit
of ``excerpt_scan`` the first ``xmodal query`` (document ranking) took 4.0 s
of CPU instead of 20.6 s, the kernels it runs still cached.  This holds as long
as a kernel reaches other kernels only through imports (none takes a jitted
function as an argument, whose code numba would cache inside the caller).  When
no source changed, one hash of all sources decides (about 1 ms); the per-module
fingerprints (parsing every source, about 0.2 s) are made only after an edit.
It runs when :mod:`app.core.dtw.kernels` (imported first by every kernel module)
and :mod:`app.core.dtw.wave` are imported.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from pathlib import Path

import numba

_SOURCES = Path(__file__).resolve().parent
_PACKAGE = __name__.rpartition(".")[0]  # "app.core.dtw"
_STAMP = "dtw-sources.sha256"  # JSON: module stem -> fingerprints()[stem], and _ALL -> fingerprint()
_ALL = "*"


def _package_imports(tree: ast.AST, modules: set[str]) -> set[str]:
    """The modules of this package (stems, ``__init__`` for the package itself) that ``tree`` imports,
    anywhere (also inside functions); names imported from the package count as its ``__init__``."""
    prefix = _PACKAGE + "."
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level > 1:  # above the package: none of its modules
                continue
            module = node.module or ""
            if node.level == 1:
                module = f"{_PACKAGE}.{module}" if module else _PACKAGE
            targets = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in targets:
            if name == _PACKAGE:
                found.add("__init__")
            elif name.startswith(prefix) and name[len(prefix):].split(".")[0] in modules:
                found.add(name[len(prefix):].split(".")[0])
    return found


def fingerprint() -> str:
    """Hash of every DTW source file and the numba version (the stamp's quick check: nothing changed)."""
    digest = hashlib.sha256(numba.__version__.encode())
    for source in sorted(_SOURCES.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()


def fingerprints() -> dict[str, str]:
    """Module stem -> hash of the numba version and the sources of the module and of every package
    module it imports, directly or through others (``__init__`` counts as a module)."""
    sources = {path.stem: path.read_bytes() for path in sorted(_SOURCES.glob("*.py"))}
    imports = {stem: _package_imports(ast.parse(text), set(sources)) for stem, text in sources.items()}
    out = {}
    for stem in sources:
        seen, todo = {stem}, [stem]
        while todo:
            for other in imports[todo.pop()] - seen:
                seen.add(other)
                todo.append(other)
        digest = hashlib.sha256(numba.__version__.encode())
        for name in sorted(seen):
            digest.update(name.encode() + b"\0" + sources[name])
        out[stem] = digest.hexdigest()
    return out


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


def _stored(stamp: Path) -> dict[str, str]:
    """The fingerprints stored in ``stamp``; none (every module stale) if missing or not ours."""
    try:
        stored = json.loads(stamp.read_text())
    except (OSError, ValueError):
        return {}
    return stored if isinstance(stored, dict) else {}


def drop_stale_caches() -> int:
    """Delete the cache files of the DTW modules whose sources (or imported sources) changed; returns how
    many files."""
    try:
        whole = fingerprint()
    except OSError:  # sources not readable (frozen build): the build's own cache dir is versioned
        return 0
    removed = 0
    for folder in cache_folders():
        stamp = folder / _STAMP
        stored = _stored(stamp)
        if stored.get(_ALL) == whole:  # the usual start: no source changed (one hash, no parsing)
            continue
        try:
            current = fingerprints()
        except (OSError, SyntaxError, ValueError):  # a source that does not parse: every module is stale
            current = {}
        stale = {stem for stem, value in current.items() if stored.get(stem) != value}
        for cached in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            # numba names them "<module>.<function>-<line>.py311[.<n>].nb?"; a module no longer here is stale too
            module = cached.name.split(".", 1)[0]
            if module in stale or module not in current:
                try:
                    cached.unlink()
                    removed += 1
                except OSError:
                    pass
        try:
            folder.mkdir(parents=True, exist_ok=True)
            stamp.write_text(json.dumps({_ALL: whole, **current}, indent=0, sort_keys=True))
        except OSError:  # read-only install: numba cannot cache there either
            pass
    return removed
