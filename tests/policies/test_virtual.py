"""Tests of hvff_gym.policies.virtual: pockets, I_LS, virtual obstacles, T_nso, virtual goals.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import pytest
from shapely import affinity

import hvff_gym
from hvff_gym import Workspace
from hvff_gym import geometry as geo
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies import virtual as vr
from hvff_gym.sim.config import DriveConfig, RangeSensorConfig
from hvff_gym.visibility import VisibilityGraph
from hvff_gym.workspace import Obstacle

TOL = 1e-9


def _known_map(ws: Workspace) -> KnownMap:
    return KnownMap.from_workspace(ws, RangeSensorConfig(), DriveConfig(), 0.3)


def _shipped(name: str) -> tuple[Workspace, KnownMap]:
    ws = hvff_gym.load_workspace(name)
    return ws, _known_map(ws)


def _ws(size: tuple[float, float], start: tuple[float, float], goal: tuple[float, float],
        obstacles: list[list[list[float]]]) -> Workspace:
    data: dict[str, Any] = {
        "format": "hvff-workspace/1", "name": "T", "size_m": list(size),
        "start": {"x": start[0], "y": start[1], "heading_deg": 0.0},
        "goal": {"x": goal[0], "y": goal[1]},
        "obstacles": [{"vertices": v} for v in obstacles],
    }
    return Workspace.from_dict(data)


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _close(p: tuple[float, float], q: tuple[float, float], tol: float = TOL) -> bool:
    return math.dist(p, q) <= tol


# ------------------------------------------------------------------ Step II: pockets


def test_u_trap_pocket_mouth_and_depth() -> None:
    _, km = _shipped("Fig2-UTrap")
    (pocket,) = vr.find_pockets(km)
    # The U's vertices (6.2,6.5) (6.5,6.5) (6.5,9.2) (9.5,9.2) (9.5,6.5) (9.8,6.5) (9.8,9.5)
    # (6.2,9.5): hull = [6.2, 9.8] x [6.5, 9.5]; the pocket is the inside [6.5, 9.5] x
    # [6.5, 9.2], closed by the hull's bottom edge between the arms' inner corners.
    assert pocket.mouth == ((6.5, 6.5), (9.5, 6.5))
    assert pocket.obstacle_indices == (0,)
    assert pocket.depth_m == pytest.approx(9.2 - 6.5)
    assert pocket.polygon.area == pytest.approx((9.5 - 6.5) * (9.2 - 6.5))
    assert pocket.mouth_width_m == pytest.approx(3.0)


def test_touching_pair_pocket_is_the_v_of_the_pair() -> None:
    _, km = _shipped("Fig3b-TouchingPair")
    (pocket,) = vr.find_pockets(km)
    # The bars' lowest corners, y = 5.522: (5.852, 5.522) of bar 0 and (10.148, 5.522) of bar 1
    # make the hull's bottom edge, which closes the V.
    assert pocket.mouth == ((5.852, 5.522), (10.148, 5.522))
    assert pocket.obstacle_indices == (0, 1)
    # Depth: the V's apex, where the inner edges (5.852,5.522)-(8.278,9.052) and its mirror
    # image about x = 8 meet, at x = 8: y = 5.522 + 3.53 * (8 - 5.852) / (8.278 - 5.852).
    assert pocket.depth_m == pytest.approx(3.53 * 2.148 / 2.426, abs=1e-9)
    # The slivers between the crossing bars' ends (depth < 0.06 m) are not pockets ...
    assert len(vr.find_pockets(km, min_depth_m=0.0, min_mouth_m=0.0)) == 6
    # ... and neither bar alone has one: the pocket exists only as the pair's.
    for bar in km.obstacles:
        assert vr.find_pockets(dataclasses.replace(km, obstacles=(bar,))) == ()


def test_a_gap_narrower_than_the_robot_joins_a_group_a_wider_one_does_not() -> None:
    _, km = _shipped("Fig3b-TouchingPair")
    bar0, bar1 = (o.polygon for o in km.obstacles)

    def pulled_apart(dx: float) -> KnownMap:
        moved = affinity.translate(bar1, xoff=dx)
        return dataclasses.replace(km, obstacles=(
            km.obstacles[0], Obstacle(tuple(moved.exterior.coords)[:-1])))

    # Moved right by dx, bar 1's top-left corner (7.722 + dx, 9.052) is the point nearest bar
    # 0's top-right corner (8.278, 9.052), at the same height: gap = dx - 0.556. At 0.2 m (below
    # the 0.5 m diameter) the bars still make a V; at 0.8 m the robot passes between them:
    # no pocket, but a narrow opening.
    for dx, gap, pockets in ((0.756, 0.2, 1), (1.356, 0.8, 0)):
        apart = pulled_apart(dx)
        assert bar0.distance(apart.obstacles[1].polygon) == pytest.approx(gap, abs=1e-9)
        found = vr.find_pockets(apart)
        assert len(found) == pockets
        openings = vr.find_narrow_openings(apart)
        if pockets:
            assert found[0].obstacle_indices == (0, 1)
            assert found[0].mouth == ((5.852, 5.522), (10.148 + dx, 5.522))
            assert openings == ()
        else:
            (opening,) = openings
            assert opening.width_m == pytest.approx(gap)
            assert _close(opening.segment[0], (8.278, 9.052), 1e-9)


def test_convex_obstacle_has_no_pocket_and_a_star_has_five() -> None:
    square = _known_map(_ws((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [_rect(3.0, 3.0, 5.0, 5.0)]))
    assert vr.find_pockets(square) == ()
    _, star = _shipped("Fig3a-Star")
    pockets = vr.find_pockets(star)
    assert len(pockets) == 5
    # Star about (8, 8), tips at radius 4, notches at radius 1 on the bisectors: each mouth is a
    # tip-to-tip chord 2 * 4 * sin(36 deg) long, 4 cos(36 deg) from the centre, so the depth
    # is 4 cos(36 deg) - 1 (the file's vertices are rounded to 1 mm).
    for pocket in pockets:
        assert pocket.mouth_width_m == pytest.approx(8.0 * math.sin(math.radians(36)), abs=2e-3)
        assert pocket.depth_m == pytest.approx(4.0 * math.cos(math.radians(36)) - 1.0, abs=2e-3)
    tips = {tuple(v) for v in star.obstacles[0].vertices[1::2]}
    assert {p for k in pockets for p in k.mouth} == tips


def test_a_wall_does_not_close_a_pocket_its_gap_is_a_narrow_opening() -> None:
    # An L hanging from the left wall, its arm ending 1.0 m above the floor: the only pocket
    # is the L's own corner (mouth from its end on the wall to the arm's tip), not the room
    # under it; the 1.0 m gap between arm and floor is a narrow opening to the bottom wall.
    ell = [[0.0, 4.0], [3.0, 4.0], [3.0, 1.0], [3.4, 1.0], [3.4, 4.4], [0.0, 4.4]]
    km = _known_map(_ws((8.0, 8.0), (1.5, 2.0), (6.0, 7.0), [ell]))
    (pocket,) = vr.find_pockets(km)
    assert pocket.mouth == ((0.0, 4.0), (3.0, 1.0))
    (opening,) = vr.find_narrow_openings(km)
    assert opening.wall == "bottom"
    assert opening.width_m == pytest.approx(1.0)
    assert opening.segment[1][1] == pytest.approx(0.0)
    assert 3.0 - TOL <= opening.segment[0][0] <= 3.4 + TOL


# ------------------------------------------------------------------ Step III: I_LS and the VO


@pytest.mark.parametrize(("name", "crossing"), [
    ("Fig2-UTrap", (8.0, 6.5)),            # o-o' is x = 8; the mouth is y = 6.5
    ("Fig3b-TouchingPair", (8.0, 5.522)),  # o-o' is x = 8; the mouth is y = 5.522
])
def test_line_of_sight_index_and_crossing(name: str, crossing: tuple[float, float]) -> None:
    ws, km = _shipped(name)
    pockets = vr.find_pockets(km)
    start, goal = (8.0, 1.5), (8.0, 14.5)
    assert (ws.start.x, ws.start.y) == start and (ws.goal.x, ws.goal.y) == goal
    assert vr.line_of_sight_index(pockets, start, goal) == 1
    (hit,) = vr.mouth_crossings(pockets, start, goal)
    assert _close(hit.point, crossing)
    assert hit.distance_m == pytest.approx(crossing[1] - 1.5)
    assert hit.entering and hit.blocked
    # From (3, 1.5) the line of sight to the goal passes left of the obstacles: at the mouth's
    # height y = 6.5 it is at x = 3 + 5 * (6.5 - 1.5) / 13 = 4.92 < 5.5, left of every vertex.
    beside = (3.0, 1.5)
    assert vr.mouth_crossings(pockets, beside, goal) == ()
    assert vr.line_of_sight_index(pockets, beside, goal) == 0


def test_hitting_the_outside_of_a_u_is_no_trap() -> None:
    _, km = _shipped("Fig2-UTrap")
    pockets = vr.find_pockets(km)
    # Along y = 8 the line of sight goes through both arms and the pocket but never crosses the
    # mouth (y = 6.5): a flat face, no local-minimum trap.
    assert vr.line_of_sight_index(pockets, (4.0, 8.0), (12.0, 8.0)) == 0
    # The goal inside the pocket, in plain sight through the mouth: crossing, but no trap.
    (hit,) = vr.mouth_crossings(pockets, (8.0, 1.5), (8.0, 8.0))
    assert hit.entering and not hit.blocked
    assert vr.line_of_sight_index(pockets, (8.0, 1.5), (8.0, 8.0)) == 0
    # Leaving the pocket through the mouth (goal below) is no trap either, from inside the
    # pocket or from above the U (through its top into the pocket, then out).
    for robot in ((8.0, 8.0), (8.0, 11.0)):
        (out,) = vr.mouth_crossings(pockets, robot, (8.0, 1.5))
        assert not out.entering and not out.blocked
        assert vr.line_of_sight_index(pockets, robot, (8.0, 1.5)) == 0


def test_robot_starting_inside_a_pocket_sets_i_ls() -> None:
    ws, km = _shipped("SPSet02")
    start, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    (cup,) = vr.find_pockets(km)
    # The cup (2.5..11.5 x 2..10, walls 0.5 thick) opens downward: mouth between the arms'
    # inner tips (3, 2) and (11, 2), depth 9.5 - 2 = 7.5; the start (5, 3.5) is inside.
    assert cup.mouth == ((3.0, 2.0), (11.0, 2.0))
    assert cup.depth_m == pytest.approx(7.5)
    assert vr.pocket_containing([cup], start) is cup
    assert vr.mouth_crossings([cup], start, goal) == ()
    assert vr.line_of_sight_index([cup], start, goal) == 1
    vo = vr.place_virtual_obstacle(km, start, goal, cup)
    # One diameter (0.5 m) from (5, 3.5) toward (14, 14.5): direction (9, 11) / sqrt(202).
    k = 0.5 / math.sqrt(9.0**2 + 11.0**2)
    assert _close(vo.centre, (5.0 + 9.0 * k, 3.5 + 11.0 * k))
    with pytest.raises(ValueError, match="inside it"):
        vr.place_virtual_obstacle(km, start, goal, cup, placement="mouth")


@pytest.mark.parametrize(("name", "mouth_y"), [("Fig2-UTrap", 6.5),
                                               ("Fig3b-TouchingPair", 5.522)])
def test_virtual_obstacle_positions(name: str, mouth_y: float) -> None:
    _, km = _shipped(name)
    pockets = vr.find_pockets(km)
    (pocket,) = pockets
    start, goal = (8.0, 1.5), (8.0, 14.5)
    # Default: one robot diameter (0.5 m) ahead of the robot on x = 8, i.e. at (8, 2.0),
    # across the line of sight and one diameter to either side: (7.5, 2.0) to (8.5, 2.0).
    near = vr.place_virtual_obstacle(km, start, goal, pocket)
    assert near.placement == "robot"
    assert _close(near.centre, (8.0, 2.0))
    assert {tuple(round(c, 9) for c in p) for p in near.segment} == {(7.5, 2.0), (8.5, 2.0)}
    # At the mouth: centred where x = 8 crosses the mouth, spanning the mouth p-p'.
    far = vr.place_virtual_obstacle(km, start, goal, pocket, placement="mouth")
    assert _close(far.centre, (8.0, mouth_y))
    assert far.segment == pocket.mouth
    # Never past the mouth: asked for 10 m ahead, it stops at the crossing.
    capped = vr.place_virtual_obstacle(km, start, goal, pocket, offset_m=10.0)
    assert _close(capped.centre, (8.0, mouth_y))
    with pytest.raises(ValueError, match="does not cross the mouth"):
        vr.place_virtual_obstacle(km, (3.0, 1.5), goal, pocket)
    with pytest.raises(ValueError, match="placement must be one of"):
        vr.place_virtual_obstacle(km, start, goal, pocket, placement="far")  # type: ignore[arg-type]


# ------------------------------------------------------------------ T_nso


@pytest.mark.parametrize(("gap", "detected"), [(1.0, True), (4.0, False)])
def test_narrow_opening_between_two_obstacles(gap: float, detected: bool) -> None:
    # Two 2 m-thick blocks across a 10 m field, ``gap`` apart about x = 5; robot below, goal
    # above, the line of sight x = 5 through the gap. Each block keeps 0.5 m (one diameter,
    # not more: no opening) from the side walls.
    left, right = 5.0 - gap / 2, 5.0 + gap / 2
    ws = _ws((10.0, 10.0), (5.0, 1.0), (5.0, 9.0),
             [_rect(0.5, 4.0, left, 6.0), _rect(right, 4.0, 9.5, 6.0)])
    km = _known_map(ws)
    openings = vr.find_narrow_openings(km)
    crossed = vr.narrow_opening_crossings(openings, (5.0, 1.0), (5.0, 9.0))
    assert vr.narrow_opening_index(openings, (5.0, 1.0), (5.0, 9.0)) == int(detected)
    if detected:
        (opening,) = crossed
        assert opening.obstacle_indices == (0, 1) and opening.wall is None
        assert opening.width_m == pytest.approx(1.0)
        # Shortest segment across: from the left block's face x = 4.5 to the right one's 5.5.
        assert sorted(p[0] for p in opening.segment) == pytest.approx([4.5, 5.5])
        # Beside the gap, the line of sight x = 2 runs into the left block instead.
        assert vr.narrow_opening_index(openings, (2.0, 1.0), (2.0, 9.0)) == 0
    else:
        assert openings == ()


def test_narrow_opening_width_bounds() -> None:
    # 0.5 m (one diameter) is too narrow to pass: not an opening; 1.5 m (three) still is, 1.6 m
    # is not (the default bound is 3 diameters).
    for gap, found in ((0.5, 0), (1.5, 1), (1.6, 0)):
        ws = _ws((10.0, 10.0), (5.0, 1.0), (5.0, 9.0),
                 [_rect(2.0, 4.0, 5.0 - gap / 2, 6.0), _rect(5.0 + gap / 2, 4.0, 8.0, 6.0)])
        assert len(vr.find_narrow_openings(_known_map(ws))) == found
    # A third obstacle inside the gap closes it.
    ws = _ws((10.0, 10.0), (5.0, 1.0), (5.0, 9.0),
             [_rect(2.0, 4.0, 4.5, 6.0), _rect(5.5, 4.0, 8.0, 6.0), _rect(4.9, 4.0, 5.1, 6.0)])
    assert vr.find_narrow_openings(_known_map(ws)) == ()


# ------------------------------------------------------------------ VGC


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_virtual_goal_chain_on_every_shipped_workspace(name: str) -> None:
    ws, km = _shipped(name)
    robot, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    graph = VisibilityGraph.from_known_map(km)
    assert graph.clearance_m == pytest.approx(km.robot_diameter_m)
    chain = vr.virtual_goal_chain(graph, robot, goal)
    assert chain is not None
    vgs = chain.virtual_goals
    assert chain.path == (robot, *vgs, goal)
    assert not vr.is_visible(km, robot, goal) and len(vgs) >= 1
    vertices = [v for o in km.obstacles for v in o.vertices]
    for vg in vgs:
        # d >= 0.5 dia_robot (Section 4.1.4.2); ours keeps the graph's one diameter.
        assert vr.clearance(km, vg) >= 0.5 * km.robot_diameter_m
        assert vr.clearance(km, vg, include_walls=True) >= graph.clearance_m - 1e-6
        # Next to an obstacle vertex: on the circle of radius d around one.
        assert min(math.dist(vg, v) for v in vertices) == pytest.approx(graph.clearance_m,
                                                                        abs=1e-3)
    # Backtracking order: the first placed (the last visited) is visible from the real goal
    # (V_rg), each from the one placed before it, and the robot sees the last placed (V_mr = 0).
    assert vr.is_visible(km, goal, vgs[-1])
    for later, earlier in itertools.pairwise(vgs):
        assert vr.is_visible(km, earlier, later)
    assert vr.is_visible(km, robot, vgs[0])
    # No virtual goal could be skipped (a straight shortcut would be shorter) ...
    path = chain.path
    for k in range(1, len(path) - 1):
        if vr.is_visible(km, path[k - 1], path[k + 1]):
            assert math.dist(path[k - 1], path[k]) + math.dist(path[k], path[k + 1]) \
                == pytest.approx(math.dist(path[k - 1], path[k + 1]), abs=1e-9)
    # ... and the chain is no longer than a grid path keeping the same clearance everywhere,
    # shortened by straight cuts that keep the radius (as the chain's own legs do).
    margin = graph.clearance_m - km.robot_radius_m
    grid = geo.grid_shortest_path(ws, cell_m=0.1, margin_m=margin, known_only=True)
    assert grid is not None
    smooth = geo.smooth_path(ws, grid, margin_m=margin, known_only=True)
    assert chain.length_m <= geo.path_length(smooth) + 0.05
    assert chain.length_m <= geo.path_length(grid)


def test_chain_is_empty_when_the_goal_is_in_sight_and_none_when_walled_off() -> None:
    km = _known_map(_ws((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [_rect(3.0, 5.0, 5.0, 7.0)]))
    graph = VisibilityGraph.from_known_map(km)
    chain = vr.virtual_goal_chain(graph, (1.0, 1.0), (7.0, 2.0))
    assert chain is not None and chain.virtual_goals == ()
    assert chain.length_m == pytest.approx(math.dist((1.0, 1.0), (7.0, 2.0)))
    # A wall across the field with a 0.4 m gap (narrower than the 0.5 m robot): no path.
    walled = _known_map(_ws((8.0, 8.0), (1.0, 1.0), (7.0, 7.0),
                            [_rect(0.0, 3.9, 3.8, 4.1), _rect(4.2, 3.9, 8.0, 4.1)]))
    assert vr.virtual_goal_chain(VisibilityGraph.from_known_map(walled), (1.0, 1.0),
                                 (7.0, 7.0)) is None


def test_chain_passes_a_gap_too_narrow_for_a_node() -> None:
    # A wall across the field with a 0.8 m gap at 3.6 < x < 4.4: the robot (0.5 m) passes with
    # 0.15 m to spare each side. At d = 1 dia no node fits in the gap (0.4 m from either side);
    # the chain still goes through it on one straight leg, which keeps the radius: it crosses
    # y = 4 within 3.6 + 0.25 <= x <= 4.4 - 0.25. At the paper's minimum d = 0.5 dia too.
    km = _known_map(_ws((8.0, 8.0), (1.0, 1.0), (7.0, 7.0),
                        [_rect(0.0, 3.9, 3.6, 4.1), _rect(4.4, 3.9, 8.0, 4.1)]))
    for d in (None, km.robot_radius_m):
        chain = vr.virtual_goal_chain(VisibilityGraph.from_known_map(km, d), (1.0, 1.0),
                                      (7.0, 7.0))
        assert chain is not None
        legs = [(a, b) for a, b in itertools.pairwise(chain.path)
                if (a[1] - 4.0) * (b[1] - 4.0) < 0.0]
        assert len(legs) == 1
        (a, b), = legs
        x = a[0] + (b[0] - a[0]) * (4.0 - a[1]) / (b[1] - a[1])
        assert 3.85 - 1e-3 <= x <= 4.15 + 1e-3


def test_query_from_a_robot_pressed_against_an_obstacle() -> None:
    _, km = _shipped("Fig2-UTrap")
    graph = VisibilityGraph.from_known_map(km)
    # Robot centre 0.24 m below the U's bottom-left arm tip (y = 6.5): 1 cm inside the radius.
    pressed = (6.35, 6.5 - 0.24)
    assert vr.clearance(km, pressed) == pytest.approx(0.24)
    chain = vr.virtual_goal_chain(graph, pressed, (8.0, 14.5))
    assert chain is not None and len(chain.virtual_goals) >= 1
    assert chain.robot == pressed
    assert vr.is_visible(km, pressed, chain.virtual_goals[0])


def test_visibility_and_clearance_checks() -> None:
    km = _known_map(_ws((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [_rect(3.0, 3.0, 5.0, 5.0)]))
    # (1, 2) is 2 m from the square's left face x = 3 and hypot(2, 1) from its corner (3, 3).
    assert vr.clearance(km, (1.0, 4.0)) == pytest.approx(2.0)
    assert vr.clearance(km, (1.0, 2.0)) == pytest.approx(math.hypot(2.0, 1.0))
    assert vr.clearance(km, (1.0, 2.0), include_walls=True) == pytest.approx(1.0)
    assert vr.clearance(km, (4.0, 4.0)) == 0.0
    # Horizontal legs below the square (y = 3 - c): c = 0.3 > radius 0.25 passes, 0.2 not.
    assert vr.is_visible(km, (1.0, 2.7), (7.0, 2.7))
    assert not vr.is_visible(km, (1.0, 2.8), (7.0, 2.8))
    # Along the bottom wall at 0.3 m; out of the field (x = 9 > 8) is never visible.
    assert vr.is_visible(km, (1.0, 0.3), (7.0, 0.3))
    assert not vr.is_visible(km, (1.0, 1.0), (9.0, 1.0))
    # Ends pressed 5 cm into the radius are pushed out to it first: at 0.2 m from the wall the
    # leg is tested at 0.25 m (visible). From 0.2 m below the square, pushed down to
    # (3.5, 2.75), straight away is visible but a leg to (6, 2.8) rises back to 0.21 m from the
    # face at x = 5 (y = 2.75 + 0.05 * 1.5 / 2.5 = 2.78).
    assert vr.is_visible(km, (1.0, 0.2), (7.0, 0.2))
    assert vr.is_visible(km, (3.5, 2.8), (3.5, 1.0))
    assert not vr.is_visible(km, (3.5, 2.8), (6.0, 2.8))


def test_arguments_are_validated() -> None:
    _, km = _shipped("Fig2-UTrap")
    with pytest.raises(ValueError, match=r"d >= 0.5 dia_robot"):
        VisibilityGraph.from_known_map(km, clearance_m=0.2)
    with pytest.raises(ValueError, match="robot_radius_m"):
        VisibilityGraph([], (8.0, 8.0), 0.0)
    with pytest.raises(ValueError, match="finite point"):
        vr.is_visible(km, (math.nan, 1.0), (2.0, 2.0))
