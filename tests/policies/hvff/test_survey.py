"""Tests of Step II (Section 5): pockets and narrow openings of the known map, hvff.survey.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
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


def test_a_u_of_three_bars_is_a_pocket_its_arms_a_corridor_apart_are_not_bridged() -> None:
    # A dead end of three bars (procedural dead-end-77): arms [2.713, 6.347] x [8.292, 8.592]
    # and x [6.792, 7.092], joined by a back bar [6.347, 6.647] x [6.792, 8.592] that touches
    # both. The arms are 1.2 m apart (over two diameters): the robot drives in between them,
    # so no bridge fills the corridor (one did while every pair of a group was bridged, and
    # the dead end had no pocket). The pocket is the corridor, closed by its open end.
    arms = [rect(2.713, 8.292, 6.347, 8.592), rect(2.713, 6.792, 6.347, 7.092)]
    ws = make_workspace(
        (16.0, 16.0), (1.0, 7.9), (14.0, 7.9), [*arms, rect(6.347, 6.792, 6.647, 8.592)]
    )
    (pocket,) = find_pockets(known_map_of(ws))
    assert pocket.obstacle_indices == (0, 1, 2)
    assert pocket.mouth == ((2.713, 7.092), (2.713, 8.292))
    assert pocket.depth_m == pytest.approx(6.347 - 2.713)
    assert pocket.polygon.area == pytest.approx((6.347 - 2.713) * (8.292 - 7.092))


def _openings_of_every_pair(km: KnownMap) -> list[tuple[object, ...]]:
    """find_narrow_openings as it was: every pair, every third obstacle (the reference)."""
    import itertools

    import shapely
    from shapely.geometry import LineString

    dia = km.robot_diameter_m
    polys = [o.polygon for o in km.obstacles]
    w, h = km.size_m
    walls = {
        "left": LineString([(0, 0), (0, h)]),
        "right": LineString([(w, 0), (w, h)]),
        "bottom": LineString([(0, 0), (w, 0)]),
        "top": LineString([(0, h), (w, h)]),
    }
    cands = [
        (polys[i], polys[j], (i, j), None) for i, j in itertools.combinations(range(len(polys)), 2)
    ]
    cands += [(polys[i], line, (i,), n) for i in range(len(polys)) for n, line in walls.items()]
    out = []
    for a, b, idx, wall in cands:
        gap = a.distance(b)
        if not dia < gap <= 3.0 * dia:
            continue
        seg = shapely.shortest_line(a, b)
        if any(polys[k].distance(seg) < 1e-6 for k in range(len(polys)) if k not in idx):
            continue
        out.append((tuple(seg.coords), gap, idx, wall))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_narrow_openings_are_those_of_every_pair(seed: int) -> None:
    # Boxes 0.3-0.9 m scattered at random over a 10 m field, robot 0.5 m: the STR-tree search
    # finds exactly the openings, in the order, that looking at every pair does.
    rng = np.random.default_rng(seed)
    boxes = []
    for _ in range(40):
        x, y = rng.uniform(1.0, 8.5, 2)
        wx, wy = rng.uniform(0.3, 0.9, 2)
        boxes.append(rect(x, y, x + wx, y + wy))
    km = known_map_of(make_workspace((10.0, 10.0), (0.3, 0.3), (9.7, 9.7), boxes))
    found = [(o.segment, o.width_m, o.obstacle_indices, o.wall) for o in find_narrow_openings(km)]
    assert found == _openings_of_every_pair(km)
    assert found  # the maps do have openings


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
