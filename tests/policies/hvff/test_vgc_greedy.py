"""Tests of the greedy virtual-goal chain (Section 4.1.4.2 as written), hvff.vgc_greedy.

Expected values are worked out by hand from the workspace files' vertices (d = one robot
diameter, 0.5 m, unless a test says otherwise); the arithmetic is in the comments.
"""

from __future__ import annotations

import itertools
import math

import pytest
from hvff_maps import clearance, is_visible, known_map_of, make_workspace, rect, shipped

import hvff_gym
from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.visibility import VisibilityGraph
from hvff_gym.policies.hvff.vgc import VirtualGoalChain, virtual_goal_chain
from hvff_gym.policies.hvff.vgc_greedy import ObstaclePerimeters, greedy_virtual_goal_chain

D = 0.5  # the default d: one robot diameter


def vertices(km: KnownMap) -> list[tuple[float, float]]:
    return [tuple(v) for o in km.obstacles for v in o.vertices]  # type: ignore[misc]


def nearest_vertex(km: KnownMap, p: tuple[float, float]) -> tuple[tuple[float, float], float]:
    """The known obstacle vertex nearest ``p`` and its distance [m]."""
    v = min(vertices(km), key=lambda v: math.dist(v, p))
    return v, math.dist(v, p)


def assert_valid_chain(km: KnownMap, chain: VirtualGoalChain, d: float) -> None:
    """Section 4.1.4.2's conditions: every virtual goal keeps d from every obstacle and wall;
    backtracking, the first placed (the last visited) is visible from the real goal (V_rg),
    each from the one placed before it, and the robot sees the last placed (V_mr = 0)."""
    vgs = chain.virtual_goals
    for vg in vgs:
        assert clearance(km, vg, include_walls=True) >= d - 1e-6
    assert is_visible(km, chain.goal, vgs[-1])
    for visited_first, visited_next in itertools.pairwise(vgs):
        assert is_visible(km, visited_next, visited_first)
    assert is_visible(km, chain.robot, vgs[0])


def chain_for(name: str, **kwargs: object) -> tuple[KnownMap, VirtualGoalChain | None]:
    ws, km = shipped(name)
    per = ObstaclePerimeters.from_scene(km.scene())
    chain = greedy_virtual_goal_chain(per, (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y))
    return km, chain


# ------------------------------------------------------------------ the paper's Figs 3a-3b


def test_fig3a_star_chain_skirts_two_points_of_the_star() -> None:
    # Robot (1.5, 1.5), goal (14.5, 14.5); the star (outer radius 4 m round (7.5, 7.5)) has a
    # point (10.828, 10.828) toward the goal. Backtracking from the goal the sight line meets
    # that point; walking the perimeter counter-clockwise (the detours either way are equal,
    # the star being symmetric about y = x, and a tie goes counter-clockwise) the last point
    # the goal sees is d beyond the upper-left point (6.184, 11.564): VG placed first. The
    # robot does not see it (the left point (4.049, 7.374) is in the way), so the walk goes
    # on round that point: VG placed second, which the robot sees (V_mr = 0).
    km, chain = chain_for("Fig3a-Star")
    assert chain is not None
    assert len(chain.virtual_goals) == 2
    first_visited, last_visited = chain.virtual_goals
    v1, d1 = nearest_vertex(km, first_visited)
    v2, d2 = nearest_vertex(km, last_visited)
    assert v1 == (4.049, 7.374) and d1 == pytest.approx(D, abs=1e-3)
    assert v2 == (6.184, 11.564) and d2 == pytest.approx(D, abs=1e-3)
    assert_valid_chain(km, chain, D)
    # Each one was needed: the robot does not see the one placed first, nor the goal the
    # one placed last.
    assert not is_visible(km, chain.robot, last_visited)
    assert not is_visible(km, chain.goal, first_visited)
    # Off the star's tip by d, outward: the vertex, then the virtual goal, seen from the
    # star's centre (7.5, 7.5).
    for vg, v in ((first_visited, v1), (last_visited, v2)):
        assert math.dist(vg, (7.5, 7.5)) > math.dist(v, (7.5, 7.5))


def test_fig3b_touching_pair_chain_rounds_one_arm() -> None:
    # Robot (8, 1.5) below, goal (8, 14.5) above the V of two touching bars (apex at the top,
    # x = 8). Backtracking from the goal over the apex and counter-clockwise (a tie again)
    # down the left arm's outer side, every point is in the goal's sight to the arm's end;
    # the point d from its outer corner (5.522, 5.748) is also in the robot's sight, so it
    # is the only virtual goal.
    km, chain = chain_for("Fig3b-TouchingPair")
    assert chain is not None
    assert len(chain.virtual_goals) == 1
    (vg,) = chain.virtual_goals
    v, dist = nearest_vertex(km, vg)
    assert v == (5.522, 5.748) and dist == pytest.approx(D, abs=1e-3)
    assert vg[0] < 5.522  # outside the arm, not inside the V
    assert_valid_chain(km, chain, D)


@pytest.mark.parametrize("name", hvff_gym.shipped_workspace_names())
def test_greedy_chain_on_every_shipped_workspace(name: str) -> None:
    km, chain = chain_for(name)
    assert chain is not None and len(chain.virtual_goals) >= 1
    assert_valid_chain(km, chain, D)
    for vg in chain.virtual_goals:  # next to an obstacle vertex (Section 4.1.3)
        assert nearest_vertex(km, vg)[1] == pytest.approx(D, abs=1e-3)


# ------------------------------------------------------------------ greedy is not shortest


def test_greedy_chain_is_longer_than_the_shortest_on_spset04() -> None:
    # SPSet04's rows of bars with 1.2 m gaps: the greedy chain skirts each row toward the end
    # the sight line to the robot points at, which need not be the gap it then has to use;
    # the visibility graph's shortest path goes straight from gap to gap. Both are valid.
    ws, km = shipped("SPSet04")
    robot, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    greedy = greedy_virtual_goal_chain(ObstaclePerimeters.from_scene(km.scene()), robot, goal)
    shortest = virtual_goal_chain(VisibilityGraph.from_scene(km.scene()), robot, goal)
    assert greedy is not None and shortest is not None
    assert_valid_chain(km, greedy, D)
    assert_valid_chain(km, shortest, D)
    assert greedy.virtual_goals != shortest.virtual_goals
    # Measured: 33.5 m against 25.7 m.
    assert greedy.length_m > shortest.length_m + 5.0
    assert len(greedy.virtual_goals) == 10


# ------------------------------------------------------------------ where the text leaves room


def test_a_side_closed_by_a_wall_is_given_up_for_the_other() -> None:
    # An L: a bar y = 4.8..5.2 from x = 1.2 to 6, and a leg x = 1.2..1.6 down to the bottom
    # wall. Robot (3, 2) right of the leg, goal (3, 8). Round the bar's left end is the
    # shorter detour (its first virtual goal d left of (1.2, 5.2), at (0.7, 5.2): 3.62 +
    # 3.94 m, against 4.48 + 4.74 m to (6.5, 5.2)), so that side is walked first: down the
    # 1.2 m corridor between the leg and the left wall, where it ends at the bottom wall
    # (the points there are within d of it). That side is given up for the other: round the
    # free end x = 6, d from its corners (6, 5.2) and (6, 4.8).
    leg_and_bar = [[1.2, 0.0], [1.6, 0.0], [1.6, 4.8], [6.0, 4.8], [6.0, 5.2], [1.2, 5.2]]
    km = known_map_of(make_workspace((10.0, 10.0), (3.0, 2.0), (3.0, 8.0), [leg_and_bar]))
    chain = greedy_virtual_goal_chain(
        ObstaclePerimeters.from_scene(km.scene()), (3.0, 2.0), (3.0, 8.0)
    )
    assert chain is not None
    assert_valid_chain(km, chain, D)
    near = [nearest_vertex(km, vg) for vg in chain.virtual_goals]
    assert {v for v, _ in near} == {(6.0, 4.8), (6.0, 5.2)}
    assert all(dist == pytest.approx(D, abs=1e-3) for _, dist in near)


def test_an_obstacle_seen_face_on_through_a_gap_gets_a_goal_on_the_sight_line() -> None:
    # A wall across y = 10..10.4 with a 1.2 m gap at 7.4 < x < 8.6, and below it a long bar
    # y = 7..7.4 from x = 1 to 14. From the goal (8, 13) the sight line x = 8 down to the
    # robot (8, 2) passes the gap and meets the bar's top face; the goal sees neither end of
    # the bar (the wall hides them), so the virtual goal goes where the sight line comes
    # within d of the bar: (8, 7.9) (Step 4: "along the line of sight"). From there the
    # right end is the shorter detour (|(8, 7.9) - (14.35, 7.75)| + |(14.35, 7.75) - robot|
    # = 6.35 + 8.57 against 7.35 + 9.33 on the left): d beyond (14, 7.4) then (14, 7).
    km = known_map_of(
        make_workspace(
            (16.0, 16.0),
            (8.0, 2.0),
            (8.0, 13.0),
            [rect(0, 10, 7.4, 10.4), rect(8.6, 10, 16, 10.4), rect(1, 7, 14, 7.4)],
        )
    )
    chain = greedy_virtual_goal_chain(
        ObstaclePerimeters.from_scene(km.scene()), (8.0, 2.0), (8.0, 13.0)
    )
    assert chain is not None
    assert_valid_chain(km, chain, D)
    on_sight = chain.virtual_goals[-1]  # placed first
    assert on_sight == pytest.approx((8.0, 7.4 + D), abs=1e-5)
    rest = [nearest_vertex(km, vg) for vg in chain.virtual_goals[:-1]]
    assert {v for v, _ in rest} <= {(14.0, 7.4), (14.0, 7.0)}
    assert all(dist == pytest.approx(D, abs=1e-3) for _, dist in rest)


def test_the_walk_switches_with_the_same_hand_to_an_obstacle_that_closes_it() -> None:
    # Bar A y = 5..5.4, x = 2..8, and block B x = 8.7..10, y = 4..6.4, 0.7 m to its right:
    # the robot fits between them (0.5 m) but no virtual goal does (it keeps d = 0.5 m from
    # both). From the goal (7, 9) round A's right end is the shorter detour (to (8, 5.9):
    # 3.26 + 4.03 m, against 6.26 + 6.53 m round the left end), but A's next point, d round
    # the corner (8, 5.4), lies 0.35 m from B. So the walk goes on round B, the obstacle in
    # the way, keeping it on the same hand (clockwise): over B's top and down its far side.
    km = known_map_of(
        make_workspace(
            (16.0, 12.0), (7.0, 2.0), (7.0, 9.0), [rect(2, 5, 8, 5.4), rect(8.7, 4, 10, 6.4)]
        )
    )
    chain = greedy_virtual_goal_chain(
        ObstaclePerimeters.from_scene(km.scene()), (7.0, 2.0), (7.0, 9.0)
    )
    assert chain is not None
    assert_valid_chain(km, chain, D)
    placed = list(reversed(chain.virtual_goals))
    assert placed[0] == pytest.approx((8.0, 5.4 + D), abs=1e-5)  # d above A's corner (8, 5.4)
    b_vertices = {(8.7, 4.0), (10.0, 4.0), (10.0, 6.4), (8.7, 6.4)}
    on_b = [nearest_vertex(km, vg)[0] in b_vertices for vg in placed[1:]]
    assert on_b and all(on_b)
    assert max(vg[0] for vg in placed) > 10.0  # round B's far side


def test_no_chain_when_the_goal_is_walled_off_or_the_bound_is_hit() -> None:
    # A wall across the field with a 0.4 m gap (narrower than the 0.5 m robot): no chain.
    walled = known_map_of(
        make_workspace(
            (8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(0.0, 3.9, 3.8, 4.1), rect(4.2, 3.9, 8.0, 4.1)]
        )
    )
    per = ObstaclePerimeters.from_scene(walled.scene())
    assert greedy_virtual_goal_chain(per, (1.0, 1.0), (7.0, 7.0)) is None
    # Fig. 3a needs two virtual goals: with a bound of one, either side fails.
    ws, km = shipped("Fig3a-Star")
    per = ObstaclePerimeters.from_scene(km.scene())
    robot, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    assert greedy_virtual_goal_chain(per, robot, goal, max_goals=1) is None
    assert greedy_virtual_goal_chain(per, robot, goal, max_goals=2) is not None


def test_goal_in_sight_needs_no_virtual_goal_and_arguments_are_validated() -> None:
    km = known_map_of(
        make_workspace((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(3.0, 5.0, 5.0, 7.0)])
    )
    per = ObstaclePerimeters.from_scene(km.scene())
    chain = greedy_virtual_goal_chain(per, (1.0, 1.0), (7.0, 2.0))
    assert chain is not None and chain.virtual_goals == ()
    with pytest.raises(ValueError, match=r"d >= 0.5 dia_robot"):
        ObstaclePerimeters.from_scene(km.scene(), clearance_m=0.2)
    with pytest.raises(ValueError, match="finite point"):
        greedy_virtual_goal_chain(per, (math.nan, 1.0), (7.0, 2.0))
