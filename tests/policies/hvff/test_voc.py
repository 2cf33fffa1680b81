"""Tests of The virtual obstacle (Section 4.1.2.2, Step 5), hvff.voc.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import math

import pytest
from hvff_maps import close, shipped

from hvff_gym.policies.hvff.line_of_sight import (
    line_of_sight_index,
    mouth_crossings,
    pocket_containing,
)
from hvff_gym.policies.hvff.survey import find_pockets
from hvff_gym.policies.hvff.voc import place_virtual_obstacle


def test_robot_starting_inside_a_pocket_sets_i_ls() -> None:
    ws, km = shipped("SPSet02")
    start, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
    (cup,) = find_pockets(km)
    # The cup (2.5..11.5 x 2..10, walls 0.5 thick) opens downward: mouth between the arms'
    # inner tips (3, 2) and (11, 2), depth 9.5 - 2 = 7.5; the start (5, 3.5) is inside.
    assert cup.mouth == ((3.0, 2.0), (11.0, 2.0))
    assert cup.depth_m == pytest.approx(7.5)
    assert pocket_containing([cup], start) is cup
    assert mouth_crossings([cup], start, goal) == ()
    assert line_of_sight_index([cup], start, goal) == 1
    vo = place_virtual_obstacle(km, start, goal, cup)
    # One diameter (0.5 m) from (5, 3.5) toward (14, 14.5): direction (9, 11) / sqrt(202).
    k = 0.5 / math.sqrt(9.0**2 + 11.0**2)
    assert close(vo.centre, (5.0 + 9.0 * k, 3.5 + 11.0 * k))
    with pytest.raises(ValueError, match="inside it"):
        place_virtual_obstacle(km, start, goal, cup, placement="mouth")


@pytest.mark.parametrize(("name", "mouth_y"), [("Fig2-UTrap", 6.5), ("Fig3b-TouchingPair", 5.522)])
def test_virtual_obstacle_positions(name: str, mouth_y: float) -> None:
    _, km = shipped(name)
    pockets = find_pockets(km)
    (pocket,) = pockets
    start, goal = (8.0, 1.5), (8.0, 14.5)
    # Default: one robot diameter (0.5 m) ahead of the robot on x = 8, i.e. at (8, 2.0),
    # across the line of sight and one diameter to either side: (7.5, 2.0) to (8.5, 2.0).
    near = place_virtual_obstacle(km, start, goal, pocket)
    assert near.placement == "robot"
    assert close(near.centre, (8.0, 2.0))
    assert {tuple(round(c, 9) for c in p) for p in near.segment} == {(7.5, 2.0), (8.5, 2.0)}
    # At the mouth: centred where x = 8 crosses the mouth, spanning the mouth p-p'.
    far = place_virtual_obstacle(km, start, goal, pocket, placement="mouth")
    assert close(far.centre, (8.0, mouth_y))
    assert far.segment == pocket.mouth
    # Never past the mouth: asked for 10 m ahead, it stops at the crossing.
    capped = place_virtual_obstacle(km, start, goal, pocket, offset_m=10.0)
    assert close(capped.centre, (8.0, mouth_y))
    with pytest.raises(ValueError, match="does not cross the mouth"):
        place_virtual_obstacle(km, (3.0, 1.5), goal, pocket)
    with pytest.raises(ValueError, match="placement must be one of"):
        place_virtual_obstacle(km, start, goal, pocket, placement="far")  # type: ignore[arg-type]
