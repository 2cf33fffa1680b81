"""The Bug policies' sensing: the point memory, free ranges, C-space obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hvff_gym.policies.bug.sensing import (
    PointMemory,
    blocking_point,
    connected,
    free_ranges,
    free_travel,
    ring_directions,
    ring_free_ranges,
)


def test_memory_keeps_one_point_per_cell_the_first_and_finds_the_near_ones() -> None:
    memory = PointMemory(0.1)
    memory.add(np.array([[1.01, 1.01], [1.09, 1.02], [3.0, 3.0]]))
    memory.add(np.array([[1.05, 1.05]]))
    assert len(memory) == 2
    assert memory.points.tolist() == [[1.01, 1.01], [3.0, 3.0]]
    assert memory.near(1.0, 1.0, 0.5).tolist() == [[1.01, 1.01]]
    memory.clear()
    assert len(memory) == 0 and memory.points.shape == (0, 2)


def test_free_range_stops_at_the_grown_disc_and_is_capped() -> None:
    dirs = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    ranges = free_ranges(np.array([[2.0, 0.3]]), dirs, 0.5, 4.0)
    assert ranges[0] == pytest.approx(2.0 - math.sqrt(0.25 - 0.09))
    assert ranges[1] == 4.0 and ranges[2] == 4.0
    # Inside a disc only the directions toward its centre are blocked.
    inside = free_ranges(np.array([[0.2, 0.0]]), dirs, 0.5, 4.0)
    assert inside[0] == 0.0 and inside[2] == 4.0
    assert free_travel(np.array([[2.0, 0.6]]), (1.0, 0.0), 0.5) == math.inf


def test_ring_free_ranges_equal_the_dense_computation() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        offsets = np.vstack((rng.uniform(-4.5, 4.5, (200, 2)), rng.uniform(-0.4, 0.4, (2, 2))))
        dense = free_ranges(offsets, ring_directions(180), 0.4, 4.0)
        np.testing.assert_allclose(ring_free_ranges(offsets, 180, 0.4, 4.0), dense, atol=1e-12)


def test_blocking_point_and_connected_obstacles() -> None:
    wall = np.stack((np.linspace(-1.0, 1.0, 21), np.full(21, 2.0)), axis=1)
    far = np.array([[5.0, 5.0]])
    points = np.vstack((wall, far))
    assert blocking_point(points, (0.0, 1.0), 0.4, 4.0) == 10  # the wall's middle
    assert blocking_point(points, (0.0, -1.0), 0.4, 4.0) == -1
    mask = connected(points, 0, 0.8)
    assert mask[:21].all() and not mask[21]


def _connected_by_matrix(points: np.ndarray, seed: int, link_m: float) -> np.ndarray:
    """The reference: grow the component over the full pairwise-distance matrix."""
    diff = points[:, None, :] - points[None, :, :]
    linked = np.einsum("ijk,ijk->ij", diff, diff) < link_m * link_m
    mask = np.zeros(points.shape[0], dtype=bool)
    mask[seed] = True
    frontier = mask.copy()
    while frontier.any():
        grown = linked[frontier].any(axis=0) & ~mask
        mask |= grown
        frontier = grown
    return mask


def test_connected_equals_the_pairwise_matrix_component() -> None:
    rng = np.random.default_rng(3)
    largest = 0
    for trial in range(60):
        m = int(rng.integers(1, 300))
        points = rng.uniform(0.0, 5.0, size=(m, 2))
        if trial % 3 == 0:  # points on a lattice of the link length: ties at the threshold
            points = np.round(points / 0.5) * 0.5
        seed = int(rng.integers(m))
        got = connected(points, seed, 0.5)
        assert np.array_equal(got, _connected_by_matrix(points, seed, 0.5))
        largest = max(largest, int(got.sum()))
    assert largest > 100  # components of many points, not only the seed
    assert connected(np.zeros((3, 2)), 1, 0.0).tolist() == [False, True, False]
