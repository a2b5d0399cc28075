"""Coarse summaries written at index time: the excerpt search's seed reads them instead of computing them.

``xmodal index`` writes, beside each feature set's store file, the block means
of every document (:func:`app.io.library.store.write_coarse`, atomically, named
by their layout's version and the generation); the library hands them to the
excerpt search (:attr:`FeatureCollection.excerpt_documents`).  A library indexed
before them (no file) searches the same, computing them on first use.
"""

import numpy as np

from app.core.dtw.excerpt.search import brute_force_excerpts, find_excerpts
from app.core.dtw.excerpt.seed import block_means
from app.io.library import MotionLibrary
from app.io.library.store import coarse_file


def test_index_writes_the_block_means_and_the_search_uses_them(class_clip_library, tmp_path):
    library = MotionLibrary(class_clip_library)
    collection = library.features("a")
    assert coarse_file(class_clip_library, "a", library.generation).is_file()
    assert collection.coarse is not None and len(collection.coarse) == len(collection)
    for seq, means in zip(collection.sequences, collection.coarse):
        np.testing.assert_allclose(means, block_means(seq), rtol=1e-6, atol=1e-6)
    documents = collection.excerpt_documents
    assert documents.coarse.documents.lengths == [len(m) for m in collection.coarse]
    query = np.asarray(collection.sequences[3][40:100], dtype=np.float64)
    want = brute_force_excerpts(query, collection.sequences, 4)
    assert find_excerpts(query, documents, 4, seed=True)[0] == want


def test_a_library_without_summaries_computes_them(class_clip_library, tmp_path):
    import shutil

    copy = tmp_path / "lib"
    shutil.copytree(class_clip_library, copy)
    generation = MotionLibrary(copy).generation
    for fs in ("a", "ahat", "ghat"):
        coarse_file(copy, fs, generation).unlink(missing_ok=True)
    collection = MotionLibrary(copy).features("a")
    assert collection.coarse is None
    query = np.asarray(collection.sequences[5][10:70], dtype=np.float64)
    assert find_excerpts(query, collection.excerpt_documents, 3, seed=True)[0] == \
        brute_force_excerpts(query, collection.sequences, 3)
