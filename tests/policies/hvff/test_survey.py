"""Tests of Step II (Section 5): pockets and narrow openings of the known map, hvff.survey.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from hvff_maps import TOL, close, known_map_of, make_workspace, rect, shipped
from shapely import affinity

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.hvff.survey import find_narrow_openings, find_pockets
from hvff_gym.workspace import Obstacle

# ------------------------------------------------------------------ Step II: pockets


def test_u_trap_pocket_mouth_and_depth() -> None:
    _, km = shipped("Fig2-UTrap")
    (pocket,) = find_pockets(km)
    # The U's vertices (6.2,6.5) (6.5,6.5) (6.5,9.2) (9.5,9.2) (9.5,6.5) (9.8,6.5) (9.8,9.5)
    # (6.2,9.5): hull = [6.2, 9.8] x [6.5, 9.5]; the pocket is the inside [6.5, 9.5] x
    # [6.5, 9.2], closed by the hull's bottom edge between the arms' inner corners.
    assert pocket.mouth == ((6.5, 6.5), (9.5, 6.5))
    assert pocket.obstacle_indices == (0,)
    assert pocket.depth_m == pytest.approx(9.2 - 6.5)
    assert pocket.polygon.area == pytest.approx((9.5 - 6.5) * (9.2 - 6.5))
    assert pocket.mouth_width_m == pytest.approx(3.0)


def test_touching_pair_pocket_is_the_v_of_the_pair() -> None:
    _, km = shipped("Fig3b-TouchingPair")
    (pocket,) = find_pockets(km)
    # The bars' lowest corners, y = 5.522: (5.852, 5.522) of bar 0 and (10.148, 5.522) of bar 1
    # make the hull's bottom edge, which closes the V.
    assert pocket.mouth == ((5.852, 5.522), (10.148, 5.522))
    assert pocket.obstacle_indices == (0, 1)
    # Depth: the V's apex, where the inner edges (5.852,5.522)-(8.278,9.052) and its mirror
    # image about x = 8 meet, at x = 8: y = 5.522 + 3.53 * (8 - 5.852) / (8.278 - 5.852).
    assert pocket.depth_m == pytest.approx(3.53 * 2.148 / 2.426, abs=1e-9)
    # The slivers between the crossing bars' ends (depth < 0.06 m) are not pockets ...
    assert len(find_pockets(km, min_depth_m=0.0, min_mouth_m=0.0)) == 6
    # ... and neither bar alone has one: the pocket exists only as the pair's.
    for bar in km.obstacles:
        assert find_pockets(dataclasses.replace(km, obstacles=(bar,))) == ()


def test_a_gap_narrower_than_the_robot_joins_a_group_a_wider_one_does_not() -> None:
    _, km = shipped("Fig3b-TouchingPair")
    bar0, bar1 = (o.polygon for o in km.obstacles)

    def pulled_apart(dx: float) -> KnownMap:
        moved = affinity.translate(bar1, xoff=dx)
        return dataclasses.replace(
            km, obstacles=(km.obstacles[0], Obstacle(tuple(moved.exterior.coords)[:-1]))
        )

    # Moved right by dx, bar 1's top-left corner (7.722 + dx, 9.052) is the point nearest bar
    # 0's top-right corner (8.278, 9.052), at the same height: gap = dx - 0.556. At 0.2 m (below
    # the 0.5 m diameter) the bars still make a V; at 0.8 m the robot passes between them:
    # no pocket, but a narrow opening.
    for dx, gap, pockets in ((0.756, 0.2, 1), (1.356, 0.8, 0)):
        apart = pulled_apart(dx)
        assert bar0.distance(apart.obstacles[1].polygon) == pytest.approx(gap, abs=1e-9)
        found = find_pockets(apart)
        assert len(found) == pockets
        openings = find_narrow_openings(apart)
        if pockets:
            assert found[0].obstacle_indices == (0, 1)
            assert found[0].mouth == ((5.852, 5.522), (10.148 + dx, 5.522))
            assert openings == ()
        else:
            (opening,) = openings
            assert opening.width_m == pytest.approx(gap)
            assert close(opening.segment[0], (8.278, 9.052), 1e-9)


def test_convex_obstacle_has_no_pocket_and_a_star_has_five() -> None:
    square = known_map_of(
        make_workspace((8.0, 8.0), (1.0, 1.0), (7.0, 7.0), [rect(3.0, 3.0, 5.0, 5.0)])
    )
    assert find_pockets(square) == ()
    _, star = shipped("Fig3a-Star")
    pockets = find_pockets(star)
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
    km = known_map_of(make_workspace((8.0, 8.0), (1.5, 2.0), (6.0, 7.0), [ell]))
    (pocket,) = find_pockets(km)
    assert pocket.mouth == ((0.0, 4.0), (3.0, 1.0))
    (opening,) = find_narrow_openings(km)
    assert opening.wall == "bottom"
    assert opening.width_m == pytest.approx(1.0)
    assert opening.segment[1][1] == pytest.approx(0.0)
    assert 3.0 - TOL <= opening.segment[0][0] <= 3.4 + TOL


# ------------------------------------------------------------------ Step II: narrow openings


def test_narrow_opening_width_bounds() -> None:
    # 0.5 m (one diameter) is too narrow to pass: not an opening; 1.5 m (three) still is, 1.6 m
    # is not (the default bound is 3 diameters).
    for gap, found in ((0.5, 0), (1.5, 1), (1.6, 0)):
        ws = make_workspace(
            (10.0, 10.0),
            (5.0, 1.0),
            (5.0, 9.0),
            [rect(2.0, 4.0, 5.0 - gap / 2, 6.0), rect(5.0 + gap / 2, 4.0, 8.0, 6.0)],
        )
        assert len(find_narrow_openings(known_map_of(ws))) == found
    # A third obstacle inside the gap closes it.
    ws = make_workspace(
        (10.0, 10.0),
        (5.0, 1.0),
        (5.0, 9.0),
        [rect(2.0, 4.0, 4.5, 6.0), rect(5.5, 4.0, 8.0, 6.0), rect(4.9, 4.0, 5.1, 6.0)],
    )
    assert find_narrow_openings(known_map_of(ws)) == ()
