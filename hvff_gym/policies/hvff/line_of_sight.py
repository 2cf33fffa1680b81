"""Step III of the paper (Section 5): the trap test ``I_LS`` and the narrow-opening test ``T_nso``.

* ``I_LS`` (Sections 4.1.2.1-4.1.2.2, Steps 3-4): :func:`mouth_crossings` answers "does the
  line of sight ``o-o'`` from robot to goal cross a pocket's mouth ``p-p'``?", and
  :func:`line_of_sight_index` is ``I_LS``: 1 if it runs into a trap that way (or the robot
  already stands in one, :func:`pocket_containing`).
* ``T_nso`` (Section 4.1.4.1): :func:`narrow_opening_crossings` and
  :func:`narrow_opening_index`, whether robot and goal sit on opposite sides of one of
  Step II's narrow openings.

Both read the pockets and openings of :mod:`~hvff_gym.policies.hvff.survey` (Step II). If
neither test fires, Step IV is plain VFF.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Point
from shapely.ops import substring

from hvff_gym.planning.visibility import EPS_M, Point2, as_point, check_point
from hvff_gym.policies.hvff.survey import NarrowOpening, Pocket


def _segment(a: Point2, b: Point2) -> LineString:
    return LineString([a, b])


@dataclass(frozen=True)
class MouthCrossing:
    """The line of sight ``o-o'`` crossing a pocket's mouth ``p-p'`` (Section 4.1.2.2, Step 4).

    Attributes:
        pocket: The pocket.
        point: Where ``o-o'`` meets ``p-p'`` [m] (the point nearest the robot if they overlap).
        distance_m: Distance from the robot to ``point`` along ``o-o'`` [m].
        entering: Whether ``o-o'`` enters the pocket there, rather than leaving it.
        blocked: Whether, past ``point``, ``o-o'`` meets the obstacles framing the pocket,
            i.e. the goal cannot be reached by driving straight through the pocket.
    """

    pocket: Pocket
    point: Point2
    distance_m: float
    entering: bool
    blocked: bool


def mouth_crossings(
    pockets: Sequence[Pocket], robot: Sequence[float], goal: Sequence[float]
) -> tuple[MouthCrossing, ...]:
    """Every pocket whose mouth the robot-goal segment ``o-o'`` meets, nearest first.

    This is the verification of Section 4.1.2.2, Steps 3-4: "If ``o-o'`` intersects ``p-p'``
    at any point along ``p-p'`` it implies that the robot's natural trajectory is in the
    direction of a trap."
    """
    o = check_point("robot", robot)
    g = check_point("goal", goal)
    sight = _segment(o, g) if o != g else LineString([o, o])
    out: list[MouthCrossing] = []
    for pocket in pockets:
        hit = sight.intersection(pocket.mouth_line)
        if hit.is_empty:
            continue
        s = min(sight.project(Point(c)) for c in shapely.get_coordinates(hit))
        point = as_point(sight.interpolate(s).coords[0])
        # Past the crossing (by 1 um, so that grazing the mouth's own corner does not count),
        # does the line of sight meet the obstacles framing the pocket?
        blocked = sight.length - s > EPS_M and pocket.frame.intersects(
            substring(sight, s + EPS_M, sight.length)
        )
        out.append(
            MouthCrossing(
                pocket=pocket,
                point=point,
                distance_m=float(s),
                entering=_enters(pocket, o, g),
                blocked=bool(blocked),
            )
        )
    return tuple(sorted(out, key=lambda c: c.distance_m))


def _enters(pocket: Pocket, robot: Point2, goal: Point2) -> bool:
    """Whether the direction robot -> goal points into the pocket across its mouth."""
    (px, py), (qx, qy) = pocket.mouth
    nx, ny = py - qy, qx - px  # a normal of the mouth ...
    inner = pocket.polygon.representative_point()
    if nx * (inner.x - px) + ny * (inner.y - py) < 0.0:  # ... turned toward the pocket
        nx, ny = -nx, -ny
    return nx * (goal[0] - robot[0]) + ny * (goal[1] - robot[1]) > 0.0


def _robot_trapped_inside(pocket: Pocket, robot: Point2, goal: Point2) -> bool:
    """Whether ``robot`` is inside ``pocket`` and its line of sight meets the pocket's frame."""
    if not pocket.polygon.buffer(-EPS_M).contains(Point(robot)):
        return False
    hit = LineString([robot, goal]).intersection(pocket.frame)
    if hit.is_empty:
        return False
    # Leaving exactly through a corner of the mouth grazes the frame in a point: not blocked.
    return hit.length > 0.0 or any(
        min(math.dist(as_point(c), m) for m in pocket.mouth) >= EPS_M
        for c in shapely.get_coordinates(hit)
    )


def line_of_sight_index(
    pockets: Sequence[Pocket], robot: Sequence[float], goal: Sequence[float]
) -> int:
    """``I_LS`` (Section 4.1.2.1): 1 if the line of sight runs into a pocket, else 0.

    ``I_LS = 1`` when the line of sight "is intercepted by obstacle likely to cause a local
    minima problem", made concrete as: the robot-goal segment crosses a pocket's mouth going
    in and, past the mouth, meets the obstacles framing the pocket (Section 4.1.2.2, Steps
    3-4); or the robot is already inside a pocket and the segment meets its frame (the robot
    starts in the trap, SPSet02: it cannot cross the mouth inward, but the trap is the same).
    Crossing a mouth on the way out, or into a pocket that holds the goal in plain sight, is no
    trap and does not count; :func:`mouth_crossings` lists every crossing.
    """
    o = check_point("robot", robot)
    g = check_point("goal", goal)
    if any(c.entering and c.blocked for c in mouth_crossings(pockets, o, g)):
        return 1
    return int(any(_robot_trapped_inside(k, o, g) for k in pockets))


def pocket_containing(pockets: Sequence[Pocket], point: Sequence[float]) -> Pocket | None:
    """The first pocket that contains ``point`` (its closure), or ``None``."""
    p = Point(check_point("point", point))
    return next((k for k in pockets if k.polygon.intersects(p)), None)


def narrow_opening_crossings(
    openings: Sequence[NarrowOpening], robot: Sequence[float], goal: Sequence[float]
) -> tuple[NarrowOpening, ...]:
    """The openings the robot-goal segment passes through (robot and goal on opposite sides)."""
    o = check_point("robot", robot)
    g = check_point("goal", goal)
    sight = _segment(o, g)
    out = []
    for opening in openings:
        hit = shapely.get_coordinates(sight.intersection(opening.line))
        # Meeting the opening only at an end means touching an obstacle, not passing through.
        if any(min(math.dist(as_point(c), e) for e in opening.segment) > EPS_M for c in hit):
            out.append(opening)
    return tuple(out)


def narrow_opening_index(
    openings: Sequence[NarrowOpening], robot: Sequence[float], goal: Sequence[float]
) -> int:
    """``T_nso`` (Section 4.1.4.1): 1 if robot and goal are on opposite sides of a narrow
    opening, i.e. the robot-goal segment passes through one, else 0."""
    return int(bool(narrow_opening_crossings(openings, robot, goal)))
