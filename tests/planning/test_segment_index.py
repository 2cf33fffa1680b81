"""Tests of hvff_gym.planning.segment_index: the grid's segment test is shapely's, bit for
bit, on segments between clear points, touching and grazing ones included."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import box

from hvff_gym.planning.segment_index import SegmentIndex
from hvff_gym.planning.visibility import VisibilityGraph


def test_meets_agrees_with_shapely_between_graph_nodes() -> None:
    rng = np.random.default_rng(0)
    cells = rng.permutation(100)[:25]
    polys = [
        box(1 + c % 10 * 0.8, 1 + c // 10 * 0.8, 1.4 + c % 10 * 0.8, 1.4 + c // 10 * 0.8)
        for c in cells
    ]
    for clearance in (0.3, 0.15):
        graph = VisibilityGraph(polys, (10.0, 10.0), 0.15, clearance_m=clearance)
        nodes, blocked = graph.nodes, graph.free_space.blocked
        i, j = np.triu_indices(len(nodes), k=1)
        want = shapely.intersects(
            blocked, shapely.linestrings(np.stack((nodes[i], nodes[j]), axis=1))
        )
        got = SegmentIndex(blocked, (10.0, 10.0)).meets(nodes[i], nodes[j])
        np.testing.assert_array_equal(got, want)
        assert 0.05 < want.mean() < 0.95  # both answers are common


def test_touching_and_grazing_segments_go_by_shapely() -> None:
    region = box(2.0, 2.0, 4.0, 4.0).union(box(6.0, 2.0, 8.0, 4.0))
    index = SegmentIndex(region, (10.0, 10.0))
    starts = np.array(
        [[1.0, 4.0], [1.0, 1.0], [1.0, 5.0], [5.0, 1.0], [1.0, 4.0 + 1e-13], [1.0, 3.0]]
    )
    ends = np.array(
        [[9.0, 4.0], [5.0, 5.0], [9.0, 5.0], [5.0, 9.0], [9.0, 4.0 + 1e-13], [9.0, 3.0]]
    )
    # along the top edges (touch), through a corner (touch), clear, clear, a hair above
    # the edges (clear), through both (crossing)
    want = shapely.intersects(region, shapely.linestrings(np.stack((starts, ends), axis=1)))
    np.testing.assert_array_equal(index.meets(starts, ends), want)
    assert want.tolist() == [True, True, False, False, False, True]
