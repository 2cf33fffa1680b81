"""hvff_gym.planning.distance_field: geodesic goal distance on hand-made and shipped workspaces."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from hvff_gym import Workspace, load_workspace
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.planning.distance_field import GoalDistanceField
from hvff_gym.planning.grid import point_to_cell


def _field(ws: Workspace) -> GoalDistanceField:
    return GoalDistanceField(ws.scene(), (ws.goal.x, ws.goal.y))


def _ws(
    obstacles: list[list[list[float]]],
    start: tuple[float, float] = (1.0, 5.0),
    goal: tuple[float, float] = (9.0, 5.0),
) -> Workspace:
    data: dict[str, Any] = {
        "format": "hvff-workspace/1",
        "name": "T",
        "size_m": [10.0, 10.0],
        "robot_diameter_m": 0.5,
        "start": {"x": start[0], "y": start[1], "heading_deg": 0.0},
        "goal": {"x": goal[0], "y": goal[1]},
        "obstacles": [{"vertices": v} for v in obstacles],
    }
    return Workspace.from_dict(data)


def test_open_field_distance_is_close_to_the_straight_line() -> None:
    field = _field(_ws([]))
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(0.5, 9.5, size=(50, 2)):
        straight = math.hypot(9.0 - x, 5.0 - y)
        d = field.distance_m(float(x), float(y))
        # Octile metric: at most 8.3 % longer than Euclidean, never shorter (up to a cell).
        assert straight - 0.1 <= d <= 1.083 * straight + 0.15
    assert field.distance_m(9.0, 5.0) <= 0.1 * math.sqrt(2) + 1e-9  # one cell diagonal


def test_a_wall_makes_the_goal_farther_than_the_straight_line() -> None:
    # A wall across the middle from y = 0 up to y = 8: the path goes over its top end.
    ws = _ws([[[4.9, 0.0], [5.1, 0.0], [5.1, 8.0], [4.9, 8.0]]])
    field = _field(ws)
    d = field.distance_m(1.0, 5.0)
    # Around the end at (5, 8 + radius): two legs of hypot(4, 3.25) = 5.15 m each.
    around = 2 * math.hypot(4.0, 3.25)
    assert around - 0.1 <= d <= 1.083 * around + 0.2
    assert d > 8.0 + 1.5  # far beyond the straight 8 m
    assert math.isinf(float(field.cost_m[point_to_cell((5.0, 4.0), 0.1, field.cost_m.shape)]))


def test_field_is_one_lipschitz_along_free_motion() -> None:
    # Moving 0.05 m changes the distance by at most ~0.05 m (plus the grid's slack).
    ws = load_workspace("Fig2-UTrap")
    field = _field(ws)
    x, y = ws.start.x, ws.start.y
    prev = field.distance_m(x, y)
    for k in range(200):
        x += 0.05 * math.cos(0.01 * k)
        y += 0.05 * math.sin(0.01 * k)
        d = field.distance_m(x, y)
        if math.isfinite(d) and math.isfinite(prev):
            assert abs(d - prev) <= 0.05 + 0.15
        prev = d


@pytest.mark.parametrize("name", ["Fig2-UTrap", "SPSet02", "SPSet05", "SPSet08"])
def test_trap_workspaces_start_far_beyond_the_straight_line(name: str) -> None:
    ws = load_workspace(name)
    field = _field(ws)
    d = field.distance_m(ws.start.x, ws.start.y)
    straight = math.hypot(ws.goal.x - ws.start.x, ws.goal.y - ws.start.y)
    assert d > straight + 1.0
    # The oracle's path keeps an extra 0.25 m margin and is smoothed; the field's path may
    # hug the obstacles, so it is no longer than the oracle's (grid slack aside).
    assert (
        d
        <= shortest_feasible_length_m(ws.scene(), (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
        * 1.083
        + 0.3
    )


def test_goal_too_close_to_an_obstacle_is_a_clear_error() -> None:
    ws = _ws([[[8.0, 4.0], [10.0, 4.0], [10.0, 6.0], [8.0, 6.0]]], goal=(7.7, 5.0))
    with pytest.raises(ValueError, match=r"no free cell within 3 cells of the goal"):
        GoalDistanceField(ws.scene(), (9.0, 5.0))
