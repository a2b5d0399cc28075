"""The feature store of a motion library: one memory-mapped array per feature set.

``LIB/features/<set>.g<generation>.npy`` holds the feature sequences of every
document of one feature set back to back, float32, shape ``(total frames, d)``
(d = 15 for ``a``, 10 for ``ahat``/``ghat``), at the library rate; the catalog
says which rows belong to which document.  The files are plain ``.npy`` so that
numpy opens them memory-mapped (:func:`numpy.load` ``mmap_mode="r"``): a query
touches only the pages it reads, and a library larger than memory still works.

float32 because the DTW kernels run twice as many float32 lanes per SIMD
instruction, and four significant digits more than the features' own accuracy
(sensor noise, mounting) would not change a ranking.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.io.atomic import commit, temporary_path
from app.io.write_faults import preallocate

from .integrity import StoreRecord, digest, record_store

STORE_DTYPE = np.float32


def feature_file(folder: str | Path, feature_set: str, generation: int) -> Path:
    """Path of the store file of ``feature_set`` for ``generation``."""
    return Path(folder) / "features" / f"{feature_set}.g{generation}.npy"


#: The coarse summaries' layout: block means of :data:`app.core.dtw.excerpt.seed.FACTOR` frames, version 1.
COARSE_TAG = "coarse8v1"


def coarse_file(folder: str | Path, feature_set: str, generation: int) -> Path:
    """Path of the coarse summaries of ``feature_set`` for ``generation`` (:func:`write_coarse`)."""
    return Path(folder) / "features" / f"{feature_set}.{COARSE_TAG}.g{generation}.npy"


def write_coarse(target: Path, arrays) -> None:
    """Each document's block means (:func:`app.core.dtw.excerpt.seed.block_means`), back to back in store
    order, float32, atomically: what the excerpt search's seed needs, made once at index time."""
    from app.core.dtw.excerpt.seed import block_means

    partial = temporary_path(target, ".partial")
    try:
        with open(partial, "wb") as f:  # a handle: given a name, np.save would append ".npy" to it
            np.save(f, np.concatenate([block_means(a) for a in arrays]).astype(STORE_DTYPE), allow_pickle=False)
        commit(partial, target)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def open_coarse(folder: str | Path, feature_set: str, generation: int, rows) -> list | None:
    """Per document (``rows``: its store ``(start, stop)``), its coarse summary rows as a view of the
    memory-mapped file; None when the file is missing or does not fit (the search then computes them)."""
    from app.core.dtw.excerpt.seed import FACTOR

    try:
        array = np.load(coarse_file(folder, feature_set, generation), mmap_mode="r", allow_pickle=False)
    except Exception:  # noqa: BLE001 -- missing or damaged (numpy raises OS/Value/EOF errors): computed instead
        return None
    rows = np.asarray(rows, dtype=np.int64).reshape(-1, 2)
    order = np.argsort(rows[:, 0], kind="stable")
    sizes = -(-(rows[order, 1] - rows[order, 0]) // FACTOR)
    starts = np.empty(len(rows), dtype=np.int64)
    starts[order] = np.concatenate([[0], np.cumsum(sizes)[:-1]]) if len(rows) else []
    if array.ndim != 2 or array.dtype != STORE_DTYPE or len(array) < int(sizes.sum()):
        return None
    array = array.view(np.ndarray)
    return [array[a:a + -(-(stop - start) // FACTOR)] for a, (start, stop) in zip(starts, rows)]


def write_generation(folder: str | Path, generation: int, feature_sets,
                     sequences) -> tuple[list[dict], list[StoreRecord]]:
    """Write the store files of a new generation.

    Parameters
    ----------
    folder : path
        The library folder.
    generation : int
    feature_sets : sequence of str
    sequences : list of dict
        Per document, feature set -> (T, d) array, or a callable returning it
        (read lazily from the previous generation); a missing key means the
        document has no such features.

    Returns
    -------
    segments : list of dict
        Per document, feature set -> ``(start, stop)`` rows.
    stores : list of StoreRecord
        The checksum and fingerprint of each file written (:mod:`.integrity`), for the catalog.
    """
    segments = [dict() for _ in sequences]
    stores = []
    (Path(folder) / "features").mkdir(parents=True, exist_ok=True)
    for fs in feature_sets:
        arrays = [(k, seq[fs]) for k, seq in enumerate(sequences) if fs in seq]
        arrays = [(k, a() if callable(a) else a) for k, a in arrays]
        dims = {a.shape[1] for _, a in arrays} or {1}
        if len(dims) != 1:
            raise ValueError(f"feature set {fs!r}: documents have different widths {sorted(dims)}")
        total = sum(len(a) for _, a in arrays)
        if total == 0:
            continue  # numpy cannot map an empty array; no document has this set
        target = feature_file(folder, fs, generation)
        partial = temporary_path(target, ".partial")  # unique per run: never another run's file
        try:
            out = np.lib.format.open_memmap(partial, mode="w+", dtype=STORE_DTYPE, shape=(total, dims.pop()))
            preallocate(partial, target)  # a full disk is an OSError here, not a SIGBUS while the rows go in
            row = 0
            for k, a in arrays:
                out[row:row + len(a)] = a
                segments[k][fs] = (row, row + len(a))
                row += len(a)
            out.flush()
            del out
            written = digest(partial)  # of the bytes as they are before the rename: what readers must find
            commit(partial, target)  # fsync, rename, fsync of the folder
            stores.append(record_store(target, fs, generation, written))
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
        write_coarse(coarse_file(folder, fs, generation), [a for _, a in arrays])
    return segments, stores


def open_feature_file(folder: str | Path, feature_set: str, generation: int) -> np.ndarray:
    """The store array of ``feature_set``, memory-mapped read-only (T_total, d) float32.

    Raises
    ------
    FileNotFoundError
        The file is missing.
    ValueError
        The file is empty, its ``.npy`` header is damaged, or it does not hold a 2-D float32
        array of the size its header says (numpy would otherwise map a short file and fail later).
    """
    path = feature_file(folder, feature_set, generation)
    if not path.is_file():
        raise FileNotFoundError(f"the feature store file {path.name} is missing")
    if path.stat().st_size == 0:
        raise ValueError(f"the feature store file {path.name} is empty")
    try:
        array = np.load(path, mmap_mode="r", allow_pickle=False)
    except FileNotFoundError:  # removed since the check (an index run committed a newer generation)
        raise FileNotFoundError(f"the feature store file {path.name} is missing") from None
    except Exception as exc:  # noqa: BLE001 -- numpy's header parser raises Value/Syntax/Token/EOF errors
        raise ValueError(f"the feature store file {path.name} cannot be opened ({str(exc)[:80]})") from None
    if not isinstance(array, np.ndarray) or array.ndim != 2 or array.dtype != STORE_DTYPE:
        raise ValueError(f"the feature store file {path.name} does not hold a 2-D float32 table")
    return array


def remove_other_generations(folder: str | Path, keep: int) -> None:
    """Delete store files (and partial writes) of every generation but ``keep``; call it only
    while holding the writer lock (:mod:`.lock`), so no other run's partial file is in use."""
    features = Path(folder) / "features"
    if not features.is_dir():
        return
    for path in features.iterdir():
        if path.name.endswith(".partial") or (path.suffix == ".npy" and not path.stem.endswith(f".g{keep}")):
            path.unlink(missing_ok=True)
