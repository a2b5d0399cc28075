"""`xmodal evaluate --sensors` compares the same columns as a query with `--sensors`: one subset rule
(app.state.retrieval.sensors) serves the evaluation too."""

from __future__ import annotations

import numpy as np

from app.core.retrieval.ranking import all_distances
from app.experiments.library_evaluation import evaluate_library, queries_from_paths
from app.io.library.library import MotionLibrary

LOWER = ["hip", "left_lower_leg", "right_lower_leg"]


def test_a_sensor_subset_evaluates_the_subset_columns_of_queries_and_documents(class_clip_library):
    library = MotionLibrary(class_clip_library)
    every = queries_from_paths([class_clip_library], library.rate, ("ghat",))
    lower = queries_from_paths([class_clip_library], library.rate, ("ghat",), sensors=LOWER)
    assert len(lower) == len(every) > 0
    # v_ghat holds two angles per place: the subset's queries keep the hip's and the lower legs' columns
    full, part = every.sequences["ghat"][0], lower.sequences["ghat"][0]
    assert part.shape == (full.shape[0], 2 * len(LOWER))
    np.testing.assert_array_equal(part, full[:, [0, 1, 6, 7, 8, 9]])

    seen = []

    def recording(queries, documents, **kwargs):
        matrix = all_distances(queries, documents, **kwargs)
        seen.append(({doc.shape[1] for doc in documents}, matrix))
        return matrix

    subset = evaluate_library(library, lower, ("ghat",), sensors=LOWER, distances=recording)["ghat"]
    whole = evaluate_library(library, every, ("ghat",), distances=recording)["ghat"]
    (subset_widths, subset_matrix), (whole_widths, whole_matrix) = seen
    assert subset_widths == {2 * len(LOWER)} and whole_widths == {10}
    assert subset.max_f.shape == whole.max_f.shape
    assert not np.array_equal(subset_matrix, whole_matrix)  # fewer places: other costs
