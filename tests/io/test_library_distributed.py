"""dask.distributed gives exactly the single-process numbers (evaluation and batch queries)."""

import numpy as np
import pytest

from app.core.retrieval.ranking import rank
from app.experiments.library_evaluation import evaluate_library, queries_from_paths
from app.io.cluster.ranking import dask_client, distributed_distances, distributed_rank
from app.io.library import MotionLibrary, index_folder

from app.core.demo import generate_clip
from app.io.c3d.file import write_c3d


def _write_clip(path, motion_class, seed):
    path.parent.mkdir(parents=True, exist_ok=True)
    write_c3d(generate_clip(motion_class, seed=seed, duration=4.0).markers, path)


@pytest.fixture(scope="module")
def client():
    # In-process workers keep the test fast (no process start-up, no pickling to other processes).
    with dask_client(workers=2, processes=False) as c:
        yield c


@pytest.fixture(scope="module")
def library_and_queries(tmp_path_factory):
    root = tmp_path_factory.mktemp("dask")
    for motion_class in ("squat", "punch", "walk"):
        for seed in range(3):
            _write_clip(root / "db" / motion_class / f"{motion_class}_{seed}.c3d", motion_class, seed)
        _write_clip(root / "q" / motion_class / f"{motion_class}_q.c3d", motion_class, 10)
    index_folder(root / "db", root / "lib")
    library = MotionLibrary(root / "lib")
    return library, queries_from_paths([root / "q"], library.rate)


def test_evaluation_on_a_local_cluster_equals_the_single_process_path(client, library_and_queries):
    library, queries = library_and_queries
    single = evaluate_library(library, queries, normalization="path_length")
    spread = evaluate_library(library, queries, normalization="path_length",
                              distances=distributed_distances(client, chunks_per_worker=1))
    for fs in single:
        np.testing.assert_array_equal(spread[fs].confusion, single[fs].confusion)
        np.testing.assert_array_equal(spread[fs].max_f, single[fs].max_f)
        np.testing.assert_array_equal(spread[fs].true_match_distribution, single[fs].true_match_distribution)
        assert spread[fs].mean_max_f == single[fs].mean_max_f


def test_distance_matrix_chunks_are_stacked_in_query_order(client, library_and_queries):
    library, queries = library_and_queries
    docs = library.features("ghat").sequences
    many = queries.sequences["ghat"] * 3  # 9 queries over 4 chunks
    from app.core.retrieval.ranking import all_distances
    np.testing.assert_array_equal(distributed_distances(client)(many, docs), all_distances(many, docs))


def test_batch_queries_on_a_local_cluster(client, library_and_queries):
    library, queries = library_and_queries
    docs = library.features("a").sequences
    spread = distributed_rank(client, queries.sequences["a"], docs, k=4)
    for query, result in zip(queries.sequences["a"], spread):
        alone = rank(query, docs, 4)
        assert result.indices.tolist() == alone.indices.tolist()
        np.testing.assert_array_equal(result.distances, alone.distances)


def test_excerpts_sharded_on_a_local_cluster_are_the_single_process_hits(client):
    from app.core.dtw.excerpt.search import brute_force_excerpts, find_excerpts
    from app.io.cluster.excerpts import distributed_excerpts, shards_by_frames

    rng = np.random.default_rng(12)
    docs = [rng.normal(size=(int(m), 4)).cumsum(0) for m in rng.integers(100, 2500, 11)]
    assert len(shards_by_frames([len(d) for d in docs], 4)) > 2  # several shards, several workers
    for index, start in ((3, 50), (8, 900)):
        q = docs[index][start:start + 40] + rng.normal(scale=0.1, size=(40, 4))
        want = brute_force_excerpts(q, docs, 7)
        assert distributed_excerpts(client, q, docs, 7) == want == find_excerpts(q, docs, 7)[0]
