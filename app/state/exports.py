"""Exports the window and the commands write: whole files, atomically, off the GUI thread.

:func:`write_table_csv` writes a table of plotted signals (the window's *Export
plots as CSV…*) through :func:`app.io.atomic.atomic_write`: a reader sees the
old file or the complete new one, and a failure leaves the target as it was.
It is a plain function of arrays, so the window takes the table on the GUI
thread and runs this in a worker.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.io.atomic import atomic_write


def write_table_csv(path: str | Path, names, values, comment: str = "") -> Path:
    """Write ``values`` under the header ``names`` to ``path``, atomically.

    Parameters
    ----------
    path : str or Path
        The CSV file; its folder must exist (:class:`OSError` otherwise).
    names : sequence of str
        One column name per column of ``values``.
    values : ndarray, shape (n_rows, len(names))
        Non-finite values are written as empty fields (gaps).
    comment : str
        A first line ``# comment`` when given.
    """
    path = Path(path)
    values = np.asarray(values, dtype=float).reshape(-1, len(names))
    with atomic_write(path, newline="") as handle:
        if comment:
            handle.write(f"# {comment}\n")
        handle.write(",".join(names) + "\n")
        for row in values:
            handle.write(",".join("" if not np.isfinite(v) else f"{v:.6g}" for v in row) + "\n")
    return path
