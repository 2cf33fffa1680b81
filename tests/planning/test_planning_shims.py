"""The old modules warn on import, name the new one, and still work with workspaces."""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest

from hvff_gym import Workspace, load_workspace
from hvff_gym.planning import distance_field, grid, search, traps, visibility


def _fresh(name: str) -> object:
    sys.modules.pop(name, None)
    with pytest.warns(DeprecationWarning, match=r"hvff_gym\.planning"):
        return importlib.import_module(name)


def test_geometry_shim_warns_and_wraps_the_planning_layer() -> None:
    geo = _fresh("hvff_gym.geometry")
    ws = load_workspace("Fig2-UTrap")
    np.testing.assert_array_equal(
        geo.free_grid(ws, 0.1, known_only=True),  # type: ignore[attr-defined]
        grid.free_grid(ws.scene(known_only=True), 0.1),
    )
    ends = ((ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
    assert geo.grid_path_exists(ws, "+y", cell_m=0.1) == search.path_exists(  # type: ignore[attr-defined]
        ws.scene(), *ends, "+y", cell_m=0.1
    )
    trap = geo.line_of_sight_trap(ws, known_only=True)  # type: ignore[attr-defined]
    assert trap == traps.line_of_sight_trap(ws.scene(known_only=True), *ends)
    assert trap is not None and trap.travel_in_pocket_m >= 1.5


def test_obstacle_indices_still_refer_to_all_the_workspace_obstacles() -> None:
    geo = _fresh("hvff_gym.geometry")
    square = [[2.0, 2.0], [3.0, 2.0], [3.0, 3.0], [2.0, 3.0]]
    touching = [[3.0, 2.0], [4.0, 2.0], [4.0, 3.0], [3.0, 3.0]]
    ws = Workspace.from_dict(
        {
            "format": "hvff-workspace/1",
            "name": "T",
            "size_m": [8.0, 8.0],
            "start": {"x": 1.0, "y": 1.0, "heading_deg": 0.0},
            "goal": {"x": 7.0, "y": 7.0},
            "obstacles": [
                {"vertices": square, "known": False},
                {"vertices": square},
                {"vertices": touching},
            ],
        }
    )
    found = geo.obstacle_clusters(ws, known_only=True)  # type: ignore[attr-defined]
    assert [members for _, members in found] == [(1, 2)]
    assert [members for _, members in geo.obstacle_clusters(ws)] == [  # type: ignore[attr-defined]
        (0, 1, 2)
    ]


def test_distance_field_and_kernel_shims() -> None:
    old = _fresh("hvff_gym.distance_field")
    kernel = _fresh("hvff_gym._field_kernel")
    ws = load_workspace("SPSet02")
    field = old.GoalDistanceField(ws)  # type: ignore[attr-defined]
    assert field.workspace is ws
    new = distance_field.GoalDistanceField(ws.scene(), (ws.goal.x, ws.goal.y))
    np.testing.assert_array_equal(field.cost_m, new.cost_m)
    free = grid.free_grid(ws.scene(), 0.1)
    r, c = np.argwhere(free)[0]
    cost = kernel.dijkstra_8(free, int(r), int(c), 0.0)  # type: ignore[attr-defined]
    np.testing.assert_array_equal(cost, search.cost_to_go(free, [((r, c), 0.0)]).cost_cells)


def test_visibility_shim_keeps_from_known_map() -> None:
    import gymnasium as gym

    vis = _fresh("hvff_gym.visibility")
    env = gym.make("HVFF-Fig2-UTrap-v0")
    km = env.unwrapped.known_map  # type: ignore[attr-defined]
    old = vis.VisibilityGraph.from_known_map(km)  # type: ignore[attr-defined]
    new = visibility.VisibilityGraph.from_scene(km.scene())
    np.testing.assert_array_equal(old.nodes, new.nodes)
    assert vis.FreeSpace.from_known_map(km).is_visible((1, 1), (2, 1))  # type: ignore[attr-defined]
    env.close()
