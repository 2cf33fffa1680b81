"""The one search core against the pure-Python searches it replaced: bit for bit on cost
fields and parents, and the same connectivity under every monotone restriction."""

from __future__ import annotations

import heapq
import math
from collections import deque

import numpy as np
import pytest

from hvff_gym import load_workspace
from hvff_gym.planning import search
from hvff_gym.planning.grid import free_grid, point_to_cell
from hvff_gym.planning.reference_length import DEFAULT_MARGIN_M


def _python_cost_to_go(
    grid: np.ndarray, sources: list[tuple[tuple[int, int], float]]
) -> tuple[np.ndarray, np.ndarray]:
    """The oracle's former pure-Python heap Dijkstra (padded, flattened grid)."""
    rows, cols = grid.shape
    stride = cols + 2
    padded = np.zeros((rows + 2, cols + 2), dtype=bool)
    padded[1:-1, 1:-1] = grid
    free = padded.ravel().tolist()
    cost = [math.inf] * len(free)
    parent = [-1] * len(free)
    heap = []
    for (r, c), d in sources:
        i = (r + 1) * stride + c + 1
        cost[i] = d
        parent[i] = -2
        heap.append((d, i))
    heapq.heapify(heap)
    steps = [
        (dr * stride + dc, math.sqrt(2.0) if dr and dc else 1.0)
        for dr in (-1, 0, 1)
        for dc in (-1, 0, 1)
        if (dr, dc) != (0, 0)
    ]
    while heap:
        d, i = heapq.heappop(heap)
        if d > cost[i]:
            continue
        for o, step in steps:
            j = i + o
            if free[j] and d + step < cost[j]:
                cost[j] = d + step
                parent[j] = i
                heapq.heappush(heap, (d + step, j))
    c = np.array(cost).reshape(rows + 2, cols + 2)[1:-1, 1:-1]
    p = np.array(parent).reshape(rows + 2, cols + 2)[1:-1, 1:-1]
    unpadded = np.where(p >= 0, (p // stride - 1) * cols + (p % stride - 1), p)
    return c, unpadded


def _python_connected(
    grid: np.ndarray, a: tuple[int, int], b: tuple[int, int], monotone: search.Monotone
) -> bool:
    """Breadth-first search over the moves ``monotone`` allows."""
    seen = {a}
    queue = deque([a])
    while queue:
        r, c = queue.popleft()
        if (r, c) == b:
            return True
        for dr, dc in search.moves(monotone):
            n = (r + dr, c + dc)
            if (
                0 <= n[0] < grid.shape[0]
                and 0 <= n[1] < grid.shape[1]
                and grid[n]
                and n not in seen
            ):
                seen.add(n)
                queue.append(n)
    return False


@pytest.mark.parametrize("name", ["SPSet08", "Fig2-UTrap"])
def test_kernel_cost_field_is_bitwise_the_pure_python_one(name: str) -> None:
    ws = load_workspace(name)
    grid = free_grid(ws.scene(), 0.05, DEFAULT_MARGIN_M)
    goal = point_to_cell((ws.goal.x, ws.goal.y), 0.05, grid.shape)
    side = (goal[0], goal[1] + 1) if grid[goal[0], goal[1] + 1] else goal
    sources = [(goal, 0.0), (side, 0.7)]  # several sources with starting costs
    expected_cost, expected_parent = _python_cost_to_go(grid, sources)
    field = search.cost_to_go(grid, sources)
    np.testing.assert_array_equal(field.cost_cells, expected_cost)
    np.testing.assert_array_equal(field.parent, expected_parent)
    assert np.isfinite(field.cost_cells).sum() > 0.5 * grid.sum()


@pytest.mark.parametrize("monotone", search.MONOTONE_VALUES)
def test_connectivity_matches_a_breadth_first_search(monotone: search.Monotone) -> None:
    rng = np.random.default_rng(3)
    agree = 0
    for _ in range(40):
        grid = rng.random((12, 14)) < 0.7
        free = np.argwhere(grid)
        a, b = (tuple(int(v) for v in free[k]) for k in rng.choice(len(free), 2))
        got = search.cells_connected(grid, a, b, monotone)
        assert got == _python_connected(grid, a, b, monotone)
        agree += got
    assert 0 < agree < 40  # both answers occur
