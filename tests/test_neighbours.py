"""The neighbour searches (lyapest.neighbours): pykdtree's plain tree, the Z-order of queries."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import cKDTree

from lyapest.neighbours import GroupedSearch, PlainTree, nearest_image, z_order


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(0)
    return rng.normal(size=(5000, 5)), rng.normal(size=(400, 5)) * 1.5


@pytest.mark.parametrize("k", [1, 8, 43])
def test_plain_tree_finds_cKDTrees_neighbours_at_the_same_distances(cloud, k):
    points, queries = cloud
    dist, idx = PlainTree(points).query(queries, k)
    ref_dist, ref_idx = cKDTree(points).query(queries, k=k)
    assert dist.shape == idx.shape == (len(queries), k) and idx.dtype == np.intp
    np.testing.assert_array_equal(idx, ref_idx.reshape(len(queries), k))
    np.testing.assert_allclose(dist, ref_dist.reshape(len(queries), k), rtol=1e-14, atol=0)


def test_plain_tree_marks_neighbours_beyond_the_bound_missing_as_cKDTree_does(cloud):
    points, queries = cloud
    bound = 0.4
    dist, idx = PlainTree(points).query(queries, 8, distance_upper_bound=bound)
    ref_dist, ref_idx = cKDTree(points).query(queries, k=8, distance_upper_bound=bound)
    missing = ~np.isfinite(ref_dist)
    assert missing.any() and (~missing).any()  # the bound cuts some neighbourhoods short
    np.testing.assert_array_equal(np.isfinite(dist), ~missing)
    np.testing.assert_array_equal(idx, ref_idx)  # missing: index len(points)
    np.testing.assert_allclose(dist[~missing], ref_dist[~missing], rtol=1e-14)


def test_plain_tree_pickles_and_answers_the_same(cloud):
    points, queries = cloud
    tree = PlainTree(points)
    copy = pickle.loads(pickle.dumps(tree))
    for a, b in zip(tree.query(queries, 8), copy.query(queries, 8), strict=True):
        np.testing.assert_array_equal(a, b)


def test_plain_tree_with_every_thread_finds_the_same_neighbours(cloud, monkeypatch):
    points, queries = cloud
    one = PlainTree(points).query(queries, 8)
    monkeypatch.setattr(PlainTree, "THREADS", None)
    for a, b in zip(one, PlainTree(points).query(queries, 8), strict=True):
        np.testing.assert_array_equal(a, b)


def test_grouped_search_in_z_order_puts_every_answer_back_at_its_query(cloud):
    points, queries = cloud
    box = np.zeros(5)
    group = np.arange(len(points)) % 3
    search = GroupedSearch(points, box, group)
    q_group = np.arange(len(queries)) % 3
    dist, idx = search.query(queries, 8, q_group)
    for g in range(3):
        rows = np.flatnonzero(group == g)
        ref_dist, ref_idx = cKDTree(points[rows]).query(queries[q_group == g], k=8)
        np.testing.assert_array_equal(idx[q_group == g], rows[ref_idx])
        np.testing.assert_allclose(dist[q_group == g], ref_dist, rtol=1e-14)


def test_z_order_of_a_grid_is_the_morton_curve():
    # 4 x 4 cells, coordinate 0 the more significant: the curve visits quadrant by
    # quadrant, each quadrant's cells in the same Z pattern.
    cells = np.array([(i, j) for i in range(4) for j in range(4)], dtype=float)
    visited = cells[np.argsort(z_order(cells))]
    expected = [(0, 0), (0, 1), (1, 0), (1, 1), (0, 2), (0, 3), (1, 2), (1, 3)]
    expected += [(2, 0), (2, 1), (3, 0), (3, 1), (2, 2), (2, 3), (3, 2), (3, 3)]
    # The batch's box is [0, 3] per coordinate: cells are quarters of it.
    np.testing.assert_array_equal(visited, np.array(expected, dtype=float))


@settings(max_examples=60, deadline=None)
@given(
    arrays(
        np.float64,
        st.tuples(st.integers(2, 60), st.integers(1, 6)),
        elements=st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False),
    )
)
def test_z_order_keeps_each_half_of_the_box_together(points):
    # Along the curve, the orthants of the batch's bounding box (the cells' top
    # bits) come one after another, in order, never interleaved.
    order = np.argsort(z_order(points), kind="stable")
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = np.where(hi > lo, hi - lo, 1.0)
    bits = min(16, 62 // points.shape[1])
    cells = np.minimum(((points - lo) / extent * 2**bits).astype(np.int64), 2**bits - 1)
    top = cells[order] >> (bits - 1)  # 0 or 1 per coordinate
    orthant = top @ (2 ** np.arange(points.shape[1] - 1, -1, -1))
    assert np.all(np.diff(orthant) >= 0)


def test_z_order_handles_a_constant_coordinate_and_a_single_point():
    points = np.column_stack([np.linspace(0, 1, 9), np.full(9, 2.5)])
    np.testing.assert_array_equal(np.argsort(z_order(points)), np.arange(9))
    assert z_order(np.array([[1.0, 2.0, 3.0]])).shape == (1,)


@settings(max_examples=60, deadline=None)
@given(arrays(float, (20, 3), elements=st.floats(-50, 50)))
def test_nearest_image_is_the_shortest_equivalent_difference(diff):
    box = np.array([2 * np.pi, 0.0, 3.0])  # periodic, not periodic, periodic
    wrapped = nearest_image(diff.copy(), box)
    np.testing.assert_array_equal(wrapped[:, 1], diff[:, 1])
    for c in (0, 2):
        turns = (diff[:, c] - wrapped[:, c]) / box[c]
        np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)  # the same point
        assert np.all(np.abs(wrapped[:, c]) <= box[c] / 2 + 1e-12)  # its nearest image
