"""Time-stretched 4 s excerpts of the HDM05 full takes are found first, with their true extent (issue 23).

Per tempo, under the default rule (1/3x to 3x, cost per query frame), for v_a and v_ĝ:
every excerpt of :func:`app.experiments.excerpt_tempo.excerpt_starts` played at that
speed (its features resampled in time) has the excerpt itself as the first hit, start
and end within 0.25 s, and no two of the top 10 overlap or touch.
``benchmarks/bench_excerpt_tempo.py`` prints the same for the other rules.
"""

import pytest

from app.core.dtw.excerpt.rule import CLASSIC, ExcerptRule
from app.core.dtw.excerpt.search import ExcerptDocuments
from app.experiments.excerpt_tempo import excerpt_starts, search_stretched, take_features


@pytest.fixture(scope="module", params=["a", "ghat"])
def takes(request, shared_data):
    if not (shared_data / "hdm05" / "c3d").is_dir():
        pytest.skip(f"the HDM05 full takes are not in {shared_data}")
    names, seqs = take_features(shared_data / "hdm05", request.param)
    return ExcerptDocuments(seqs), seqs


@pytest.mark.data
@pytest.mark.parametrize("speed", [1 / 3, 0.5, 1.0, 2.0, 3.0], ids=lambda s: f"{s:.2f}x")
def test_a_stretched_excerpt_is_found_first_with_its_extent(takes, speed):
    documents, seqs = takes
    excerpts = excerpt_starts(seqs, 2)
    assert len(excerpts) == 4
    for doc, first in excerpts:
        hits, outcome = search_stretched(documents, seqs, doc, first, speed, ExcerptRule())
        assert outcome.right, (speed, doc, first, hits[:2])
        for a in hits:
            for b in hits:
                if a is not b and a.document == b.document:
                    assert a.end + 1 < b.start or b.end + 1 < a.start  # neither overlapping nor touching


@pytest.mark.data
def test_the_old_rule_misses_the_excerpts_at_three_times_the_speed(takes):
    # the measurement that motivated the rule: under 1/2x-2x a 3x excerpt cannot be matched at its extent
    documents, seqs = takes
    doc, first = excerpt_starts(seqs, 2)[0]
    assert not search_stretched(documents, seqs, doc, first, 3.0, CLASSIC)[1].right
