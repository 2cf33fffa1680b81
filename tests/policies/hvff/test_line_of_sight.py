"""Tests of Step III (Section 5): I_LS and T_nso, hvff.line_of_sight.

Expected values are worked out by hand from the workspace files' vertices; the arithmetic is
in the comments next to each literal.
"""

from __future__ import annotations

import pytest
from hvff_maps import close, known_map_of, make_workspace, rect, shipped

from hvff_gym.policies.hvff.line_of_sight import (
    line_of_sight_index,
    mouth_crossings,
    narrow_opening_crossings,
    narrow_opening_index,
)
from hvff_gym.policies.hvff.survey import find_narrow_openings, find_pockets

# ------------------------------------------------------------------ I_LS


@pytest.mark.parametrize(
    ("name", "crossing"),
    [
        ("Fig2-UTrap", (8.0, 6.5)),  # o-o' is x = 8; the mouth is y = 6.5
        ("Fig3b-TouchingPair", (8.0, 5.522)),  # o-o' is x = 8; the mouth is y = 5.522
    ],
)
def test_line_of_sight_index_and_crossing(name: str, crossing: tuple[float, float]) -> None:
    ws, km = shipped(name)
    pockets = find_pockets(km)
    start, goal = (8.0, 1.5), (8.0, 14.5)
    assert (ws.start.x, ws.start.y) == start and (ws.goal.x, ws.goal.y) == goal
    assert line_of_sight_index(pockets, start, goal) == 1
    (hit,) = mouth_crossings(pockets, start, goal)
    assert close(hit.point, crossing)
    assert hit.distance_m == pytest.approx(crossing[1] - 1.5)
    assert hit.entering and hit.blocked
    # From (3, 1.5) the line of sight to the goal passes left of the obstacles: at the mouth's
    # height y = 6.5 it is at x = 3 + 5 * (6.5 - 1.5) / 13 = 4.92 < 5.5, left of every vertex.
    beside = (3.0, 1.5)
    assert mouth_crossings(pockets, beside, goal) == ()
    assert line_of_sight_index(pockets, beside, goal) == 0


def test_hitting_the_outside_of_a_u_is_no_trap() -> None:
    _, km = shipped("Fig2-UTrap")
    pockets = find_pockets(km)
    # Along y = 8 the line of sight goes through both arms and the pocket but never crosses the
    # mouth (y = 6.5): a flat face, no local-minimum trap.
    assert line_of_sight_index(pockets, (4.0, 8.0), (12.0, 8.0)) == 0
    # The goal inside the pocket, in plain sight through the mouth: crossing, but no trap.
    (hit,) = mouth_crossings(pockets, (8.0, 1.5), (8.0, 8.0))
    assert hit.entering and not hit.blocked
    assert line_of_sight_index(pockets, (8.0, 1.5), (8.0, 8.0)) == 0
    # Leaving the pocket through the mouth (goal below) is no trap either, from inside the
    # pocket or from above the U (through its top into the pocket, then out).
    for robot in ((8.0, 8.0), (8.0, 11.0)):
        (out,) = mouth_crossings(pockets, robot, (8.0, 1.5))
        assert not out.entering and not out.blocked
        assert line_of_sight_index(pockets, robot, (8.0, 1.5)) == 0


# ------------------------------------------------------------------ T_nso


@pytest.mark.parametrize(("gap", "detected"), [(1.0, True), (4.0, False)])
def test_narrow_opening_between_two_obstacles(gap: float, detected: bool) -> None:
    # Two 2 m-thick blocks across a 10 m field, ``gap`` apart about x = 5; robot below, goal
    # above, the line of sight x = 5 through the gap. Each block keeps 0.5 m (one diameter,
    # not more: no opening) from the side walls.
    left, right = 5.0 - gap / 2, 5.0 + gap / 2
    ws = make_workspace(
        (10.0, 10.0),
        (5.0, 1.0),
        (5.0, 9.0),
        [rect(0.5, 4.0, left, 6.0), rect(right, 4.0, 9.5, 6.0)],
    )
    km = known_map_of(ws)
    openings = find_narrow_openings(km)
    crossed = narrow_opening_crossings(openings, (5.0, 1.0), (5.0, 9.0))
    assert narrow_opening_index(openings, (5.0, 1.0), (5.0, 9.0)) == int(detected)
    if detected:
        (opening,) = crossed
        assert opening.obstacle_indices == (0, 1) and opening.wall is None
        assert opening.width_m == pytest.approx(1.0)
        # Shortest segment across: from the left block's face x = 4.5 to the right one's 5.5.
        assert sorted(p[0] for p in opening.segment) == pytest.approx([4.5, 5.5])
        # Beside the gap, the line of sight x = 2 runs into the left block instead.
        assert narrow_opening_index(openings, (2.0, 1.0), (2.0, 9.0)) == 0
    else:
        assert openings == ()
