"""hvff_gym.planning.reference_length: the oracle's planned path and the benchmark's reference
length are short, feasible, keep the margin, and do not depend on the cache."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from shapely.geometry import LineString

import hvff_gym
from hvff_gym.planning import (
    DEFAULT_MARGIN_M,
    plan_path,
    reference_length,
    search,
    shortest_feasible_length_m,
)
from hvff_gym.planning.cspace import inflated_obstacles
from hvff_gym.planning.grid import cached_free_grid
from hvff_gym.planning.paths import path_length


def _workspace(obstacles: list[dict[str, Any]]) -> hvff_gym.Workspace:
    return hvff_gym.Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "Room",
            "size_m": [10.0, 10.0],
            "start": {"x": 2.0, "y": 2.0, "heading_deg": 0.0},
            "goal": {"x": 8.0, "y": 8.0},
            "obstacles": obstacles,
        }
    )


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_planned_length_lies_between_straight_line_and_grid_path(name: str) -> None:
    ws = hvff_gym.load_workspace(name)
    start, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    plan = plan_path(ws.scene(), start, goal)
    astar = search.shortest_path(ws.scene(), start, goal, margin_m=DEFAULT_MARGIN_M)
    assert astar is not None
    straight = math.dist(start, goal)
    assert straight <= plan.length_m <= path_length(astar)
    # The cached search from the goal finds a grid path exactly as short as a search from the
    # start.
    assert plan.grid_length_m == pytest.approx(path_length(astar), abs=1e-9)
    # Smoothing is worth something: at least 2 % shorter than the grid path.
    assert plan.length_m < 0.98 * plan.grid_length_m
    assert shortest_feasible_length_m(ws.scene(), start, goal) == plan.length_m
    np.testing.assert_array_equal(plan.points[0], start)
    np.testing.assert_array_equal(plan.points[-1], goal)


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_planned_path_keeps_the_margin(name: str) -> None:
    ws = hvff_gym.load_workspace(name)
    plan = plan_path(ws.scene(), (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
    # Every leg clears the obstacles by the margin, up to the grid's sub-millimetre error
    # on legs between adjacent cell centres that the smoothing kept.
    region = inflated_obstacles(ws.scene(), DEFAULT_MARGIN_M - 0.005)
    assert not region.intersects(LineString(plan.points))


def test_no_path_at_all_raises() -> None:
    sealed = _workspace([{"vertices": [[0.0, 4.9], [10.0, 4.9], [10.0, 5.1], [0.0, 5.1]]}])
    with pytest.raises(ValueError, match="no collision-free path"):
        plan_path(sealed.scene(), (2.0, 2.0), (8.0, 8.0))


def test_cold_and_warm_planning_give_the_same_plan() -> None:
    ws = hvff_gym.load_workspace("SPSet07")
    start, goal = (ws.start.x + 0.1, ws.start.y), (ws.goal.x, ws.goal.y)
    warm = plan_path(ws.scene(), start, goal)
    reference_length.goal_cost_to_go.cache_clear()
    cached_free_grid.cache_clear()
    cold = plan_path(ws.scene(), start, goal)
    np.testing.assert_array_equal(warm.points, cold.points)
