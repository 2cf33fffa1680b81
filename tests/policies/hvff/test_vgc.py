"""Tests of The virtual goals (Section 4.1.4) and the visibility checks they rest on, hvff.vgc.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import itertools
import math

import pytest
from hvff_maps import clearance, is_visible, known_map_of, make_workspace, rect, shipped

import hvff_gym
from hvff_gym.planning import paths, search
from hvff_gym.planning.visibility import VisibilityGraph
from hvff_gym.policies.hvff.vgc import virtual_goal_chain

# ------------------------------------------------------------------ VGC


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_virtual_goal_chain_on_every_shipped_workspace(name: str) -> None:
    ws, km = shipped(name)
    robot, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    graph = VisibilityGraph.from_scene(km.scene())
    assert graph.clearance_m == pytest.approx(km.robot_diameter_m)
    chain = virtual_goal_chain(graph, robot, goal)
    assert chain is not None
    vgs = chain.virtual_goals
    assert chain.path == (robot, *vgs, goal)
    assert not is_visible(km, robot, goal) and len(vgs) >= 1
    vertices = [v for o in km.obstacles for v in o.vertices]
    for vg in vgs:
        # d >= 0.5 dia_robot (Section 4.1.4.2); ours keeps the graph's one diameter.
        assert clearance(km, vg) >= 0.5 * km.robot_diameter_m
        assert clearance(km, vg, include_walls=True) >= graph.clearance_m - 1e-6
        # Next to an obstacle vertex: on the circle of radius d around one.
        assert min(math.dist(vg, v) for v in vertices) == pytest.approx(graph.clearance_m, abs=1e-3)
    # Backtracking order: the first placed (the last visited) is visible from the real goal
    # (V_rg), each from the one placed before it, and the robot sees the last placed (V_mr = 0).
    assert is_visible(km, goal, vgs[-1])
    for later, earlier in itertools.pairwise(vgs):
        assert is_visible(km, earlier, later)
    assert is_visible(km, robot, vgs[0])
    # No virtual goal could be skipped (a straight shortcut would be shorter) ...
    path = chain.path
    for k in range(1, len(path) - 1):
        if is_visible(km, path[k - 1], path[k + 1]):
            assert math.dist(path[k - 1], path[k]) + math.dist(
                path[k], path[k + 1]
            ) == pytest.approx(math.dist(path[k - 1], path[k + 1]), abs=1e-9)
    # ... and the chain is no longer than a grid path keeping the same clearance everywhere,
    # shortened by straight cuts that keep the radius (as the chain's own legs do).
    margin = graph.clearance_m - km.robot_radius_m
    scene = ws.scene(known_only=True)
    grid = search.shortest_path(
        scene, (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y), cell_m=0.1, margin_m=margin
    )
    assert grid is not None
    smooth = paths.smooth_path(scene, grid, margin_m=margin)
    assert chain.length_m <= paths.path_length(smooth) + 0.05
    assert chain.length_m <= paths.path_length(grid)


def test_chain_is_empty_when_the_goal_is_in_sight_and_none_when_walled_off() -> None:
    km = known_map_of(
        make_workspace((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(3.0, 5.0, 5.0, 7.0)])
    )
    graph = VisibilityGraph.from_scene(km.scene())
    chain = virtual_goal_chain(graph, (1.0, 1.0), (7.0, 2.0))
    assert chain is not None and chain.virtual_goals == ()
    assert chain.length_m == pytest.approx(math.dist((1.0, 1.0), (7.0, 2.0)))
    # A wall across the field with a 0.4 m gap (narrower than the 0.5 m robot): no path.
    walled = known_map_of(
        make_workspace(
            (8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(0.0, 3.9, 3.8, 4.1), rect(4.2, 3.9, 8.0, 4.1)]
        )
    )
    assert (
        virtual_goal_chain(VisibilityGraph.from_scene(walled.scene()), (1.0, 1.0), (7.0, 7.0))
        is None
    )


def test_chain_passes_a_gap_too_narrow_for_a_node() -> None:
    # A wall across the field with a 0.8 m gap at 3.6 < x < 4.4: the robot (0.5 m) passes with
    # 0.15 m to spare each side. At d = 1 dia no node fits in the gap (0.4 m from either side);
    # the chain still goes through it on one straight leg, which keeps the radius: it crosses
    # y = 4 within 3.6 + 0.25 <= x <= 4.4 - 0.25. At the paper's minimum d = 0.5 dia too.
    km = known_map_of(
        make_workspace(
            (8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(0.0, 3.9, 3.6, 4.1), rect(4.4, 3.9, 8.0, 4.1)]
        )
    )
    for d in (None, km.robot_radius_m):
        chain = virtual_goal_chain(
            VisibilityGraph.from_scene(km.scene(), d), (1.0, 1.0), (7.0, 7.0)
        )
        assert chain is not None
        legs = [
            (a, b) for a, b in itertools.pairwise(chain.path) if (a[1] - 4.0) * (b[1] - 4.0) < 0.0
        ]
        assert len(legs) == 1
        ((a, b),) = legs
        x = a[0] + (b[0] - a[0]) * (4.0 - a[1]) / (b[1] - a[1])
        assert 3.85 - 1e-3 <= x <= 4.15 + 1e-3


def test_query_from_a_robot_pressed_against_an_obstacle() -> None:
    _, km = shipped("Fig2-UTrap")
    graph = VisibilityGraph.from_scene(km.scene())
    # Robot centre 0.24 m below the U's bottom-left arm tip (y = 6.5): 1 cm inside the radius.
    pressed = (6.35, 6.5 - 0.24)
    assert clearance(km, pressed) == pytest.approx(0.24)
    chain = virtual_goal_chain(graph, pressed, (8.0, 14.5))
    assert chain is not None and len(chain.virtual_goals) >= 1
    assert chain.robot == pressed
    assert is_visible(km, pressed, chain.virtual_goals[0])


def test_shortest_path_breaks_ties_as_floyd_warshall_did() -> None:
    # From inside the U (left arm x = 6.2..6.5, tip at y = 6.5) to (4.9, 8.7) outside it, the
    # way leaves by the mouth and rounds the left arm's tip on the nodes d = 0.5 m from its
    # two corners: (7, 6.5) -> (6.5, 6) -> (5.7, 6.5) and (7, 6.5) -> (6.2, 6) -> (5.7, 6.5)
    # have legs hypot(0.5, 0.5) and hypot(0.8, 0.5) in either order, exactly as long. The
    # all-pairs Floyd-Warshall this package used kept the way through the lower-numbered
    # node, (6.2, 6); the single-source Dijkstra must keep it too (a plain Dijkstra keeps the
    # one it relaxes first, (6.5, 6), and hvff's episodes would change).
    _, km = shipped("Fig2-UTrap")
    graph = VisibilityGraph.from_scene(km.scene())
    path = graph.shortest_path((7.8, 8.6), (4.9, 8.7))
    assert path is not None
    inner = path[1:-1]
    assert len(inner) == 3
    for got, want in zip(inner, [(7.0, 6.5), (6.2, 6.0), (5.7, 6.5)], strict=True):
        assert got == pytest.approx(want, abs=1e-5)
    legs = [math.dist(a, b) for a, b in itertools.pairwise(inner)]
    assert legs == pytest.approx([math.hypot(0.8, 0.5), math.hypot(0.5, 0.5)], abs=1e-5)


# ------------------------------------------------------------------ visibility and clearance


def test_visibility_and_clearance_checks() -> None:
    km = known_map_of(
        make_workspace((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(3.0, 3.0, 5.0, 5.0)])
    )
    # (1, 2) is 2 m from the square's left face x = 3 and hypot(2, 1) from its corner (3, 3).
    assert clearance(km, (1.0, 4.0)) == pytest.approx(2.0)
    assert clearance(km, (1.0, 2.0)) == pytest.approx(math.hypot(2.0, 1.0))
    assert clearance(km, (1.0, 2.0), include_walls=True) == pytest.approx(1.0)
    assert clearance(km, (4.0, 4.0)) == 0.0
    # Horizontal legs below the square (y = 3 - c): c = 0.3 > radius 0.25 passes, 0.2 not.
    assert is_visible(km, (1.0, 2.7), (7.0, 2.7))
    assert not is_visible(km, (1.0, 2.8), (7.0, 2.8))
    # Along the bottom wall at 0.3 m; out of the field (x = 9 > 8) is never visible.
    assert is_visible(km, (1.0, 0.3), (7.0, 0.3))
    assert not is_visible(km, (1.0, 1.0), (9.0, 1.0))
    # Ends pressed 5 cm into the radius are pushed out to it first: at 0.2 m from the wall the
    # leg is tested at 0.25 m (visible). From 0.2 m below the square, pushed down to
    # (3.5, 2.75), straight away is visible but a leg to (6, 2.8) rises back to 0.21 m from the
    # face at x = 5 (y = 2.75 + 0.05 * 1.5 / 2.5 = 2.78).
    assert is_visible(km, (1.0, 0.2), (7.0, 0.2))
    assert is_visible(km, (3.5, 2.8), (3.5, 1.0))
    assert not is_visible(km, (3.5, 2.8), (6.0, 2.8))


def test_arguments_are_validated() -> None:
    _, km = shipped("Fig2-UTrap")
    with pytest.raises(ValueError, match=r"d >= 0.5 dia_robot"):
        VisibilityGraph.from_scene(km.scene(), clearance_m=0.2)
    with pytest.raises(ValueError, match="robot_radius_m"):
        VisibilityGraph([], (8.0, 8.0), 0.0)
    with pytest.raises(ValueError, match="finite point"):
        is_visible(km, (math.nan, 1.0), (2.0, 2.0))
