"""Keep numba's on-disk cache of the DTW kernels consistent with their sources.

numba invalidates a cached function only when *its own* source file changes.
The DTW kernels call each other across modules (``batch.matrix`` inlines
``batch.lanes`` and ``codegen.simd``), so after an edit or an upgrade that touches
one module, another module's cache would keep running the old machine code.
:func:`drop_stale_caches` fingerprints, per module of the package and its
subpackages, its source and the sources of every package module it imports,
directly or not (read from the import statements), together with the numba
version; the cache files of a module whose fingerprint differs from the one
stored beside the cache are deleted, so they are rebuilt from the current
sources.  An edit then costs the compile of the kernels that can see it, not
of all of them: after an edit of ``excerpt_scan`` (now ``excerpt/scan.py``) the
first ``xmodal query`` (document ranking) took 4.0 s
of CPU instead of 20.6 s, the kernels it runs still cached.  This holds as long
as a kernel reaches other kernels only through imports (none takes a jitted
function as an argument, whose code numba would cache inside the caller).  When
no source changed, one hash of all sources decides (about 1 ms); the per-module
fingerprints (parsing every source, about 0.2 s) are made only after an edit.
numba keeps one cache folder per source folder, so every subpackage has its own
folder and its own stamp (each stamp holds the fingerprints of all modules).
It runs when :mod:`app.core.dtw.pair.kernels` (imported first by every kernel module)
and :mod:`app.core.dtw.pair.wave` are imported.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from pathlib import Path

import numba

_SOURCES = Path(__file__).resolve().parents[1]  # app/core/dtw: the package, its subpackages below
_PACKAGE = __name__.rsplit(".", 2)[0]  # "app.core.dtw"
_STAMP = "dtw-sources.sha256"  # JSON: module key -> fingerprints()[key], and _ALL -> fingerprint()
_ALL = "*"


def _sources() -> list[Path]:
    """Every source file of the package and its subpackages, in a fixed order."""
    return sorted(path for path in _SOURCES.rglob("*.py") if "__pycache__" not in path.parts)


def _key(path: Path) -> str:
    """A module's key: its path below the package without ``.py`` (``"pair/kernels"``, ``"__init__"``)."""
    return path.relative_to(_SOURCES).with_suffix("").as_posix()


def _module_key(name: str, modules: set[str]) -> str | None:
    """The key of the package module that importing the dotted ``name`` reads: the longest prefix of
    ``name`` that is a module of the package (a subpackage counts as its ``__init__``), or None."""
    if name != _PACKAGE and not name.startswith(_PACKAGE + "."):
        return None
    parts = name[len(_PACKAGE) + 1:].split(".") if name != _PACKAGE else []
    for end in range(len(parts), -1, -1):
        stem = "/".join(parts[:end])
        if stem in modules:
            return stem
        package = f"{stem}/__init__" if stem else "__init__"
        if package in modules:
            return package
    return None


def _package_imports(tree: ast.AST, modules: set[str], package: str = _PACKAGE) -> set[str]:
    """The modules of this package (keys, ``__init__`` for a package itself) that ``tree``, a module of the
    (sub)package ``package``, imports anywhere (also inside functions); names imported from a package count
    as its ``__init__``."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = package.split(".")
                if node.level - 1 >= len(base):
                    continue
                base = base[:len(base) - (node.level - 1)]
                module = ".".join(base + ([module] if module else []))
            targets = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in targets:
            key = _module_key(name, modules)
            if key is not None:
                found.add(key)
    return found


def fingerprint() -> str:
    """Hash of every DTW source file and the numba version (the stamp's quick check: nothing changed)."""
    digest = hashlib.sha256(numba.__version__.encode())
    for source in _sources():
        digest.update(_key(source).encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()


def fingerprints() -> dict[str, str]:
    """Module key -> hash of the numba version and the sources of the module and of every package
    module it imports, directly or through others (a package's ``__init__`` counts as a module)."""
    sources = {_key(path): path.read_bytes() for path in _sources()}
    imports = {}
    for key, text in sources.items():
        package = ".".join([_PACKAGE] + key.split("/")[:-1])
        imports[key] = _package_imports(ast.parse(text), set(sources), package)
    out = {}
    for key in sources:
        seen, todo = {key}, [key]
        while todo:
            for other in imports[todo.pop()] - seen:
                seen.add(other)
                todo.append(other)
        digest = hashlib.sha256(numba.__version__.encode())
        for name in sorted(seen):
            digest.update(name.encode() + b"\0" + sources[name])
        out[key] = digest.hexdigest()
    return out


def source_folders() -> list[Path]:
    """The package folder and every subpackage folder (numba caches the modules of each in its own folder)."""
    return sorted({path.parent for path in _sources()})


def cache_folder(sources: Path) -> Path:
    """Where numba keeps the cache of the modules in the source folder ``sources``: ``__pycache__``
    beside them, or, when ``$NUMBA_CACHE_DIR`` is set, the folder numba's
    ``UserProvidedCacheLocator`` derives from it (it exists once something was
    cached; the stamp is written there up front so a later process trusts it)."""
    custom = numba.config.CACHE_DIR  # what numba itself uses (it reads $NUMBA_CACHE_DIR when imported)
    if custom:
        from numba.core.caching import UserProvidedCacheLocator
        subpath = UserProvidedCacheLocator.get_suitable_cache_subpath(str(sources / "__init__.py"))
        return Path(custom) / subpath
    return sources / "__pycache__"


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
    removed, current = 0, None
    for sources in source_folders():
        folder = cache_folder(sources)
        prefix = sources.relative_to(_SOURCES)
        stamp = folder / _STAMP
        stored = _stored(stamp)
        if stored.get(_ALL) == whole:  # the usual start: no source changed (one hash, no parsing)
            continue
        if current is None:  # parsed once, for the first folder whose stamp is out of date
            try:
                current = fingerprints()
            except (OSError, SyntaxError, ValueError):  # a source that does not parse: every module is stale
                current = {}
        stale = {stem for stem, value in current.items() if stored.get(stem) != value}
        for cached in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            # numba names them "<module>.<function>-<line>.py311[.<n>].nb?"; a module no longer here is stale too
            module = (prefix / cached.name.split(".", 1)[0]).as_posix()
            if module in stale or module not in current:
                try:
                    cached.unlink()
                    removed += 1
                except OSError:
                    pass
        # a unique temporary file and a rename: another process (a second test worker, a second window)
        # reading the stamp meanwhile sees the old one or the new one, never half of it
        temporary = stamp.with_name(f"{stamp.name}.{os.getpid()}.{id(current):x}.tmp")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            temporary.write_text(json.dumps({_ALL: whole, **current}, indent=0, sort_keys=True))
            os.replace(temporary, stamp)
        except OSError:  # read-only install (numba cannot cache there either) or a full disk
            try:
                temporary.unlink(missing_ok=True)
            except OSError:
                pass
    return removed
