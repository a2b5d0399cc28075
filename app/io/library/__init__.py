"""A motion library on disk: SQLite catalog + memory-mapped feature store.

Modules
-------
labels   : class and actor from HDM05/CMU names or the folder
catalog  : :class:`Catalog`, the SQLite tables (documents, segments, failures)
store    : one float32 ``.npy`` per feature set, memory-mapped
extract  : reads a file into its library features (computed by app.core.features.extraction), content hashes
indexer  : :func:`index_folder` (re-indexes only what changed)
library  : :class:`MotionLibrary`, reading documents and sequences
"""

from .catalog import Catalog, DocumentRecord
from .indexer import IndexReport, discover, index_folder
from .labels import MotionLabels, parse_labels
from .library import FeatureCollection, MotionLibrary, is_library

__all__ = ["Catalog", "DocumentRecord", "IndexReport", "discover", "index_folder", "MotionLabels",
           "parse_labels", "FeatureCollection", "MotionLibrary", "is_library"]
