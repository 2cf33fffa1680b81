"""The one trap definition: concave pockets and the line-of-sight index ``I_LS``.

A *pocket* is a concavity of an obstacle or of a group of obstacles closer than a robot
diameter (:func:`find_pockets`): the convex hull minus the obstacles, closed by its mouth
``p-p'`` (the paper's Section 4.1.2.2, Steps 1-2; Fig. 3b's V of two touching bars is a
pocket of the pair). A straight drive toward a target *runs into a trap* when the segment
robot-target crosses a pocket's mouth going in and then meets the obstacles framing it, or
when the robot already stands in a pocket and the segment meets its frame:
:func:`line_of_sight_index`, the paper's ``I_LS`` (Section 4.1.2.1).

Everything that asks "is there a trap on the line of sight?" asks it here:

- HVFF (:mod:`hvff_gym.policies.hvff`) evaluates ``I_LS`` on the *known* obstacles
  (``KnownMap.scene()``), from the robot's position, at every check of Step III;
- the workspace tests certify a trap workspace, and the procedural generator keeps a trap it
  places, with :func:`line_of_sight_trap`: ``I_LS`` from the start to the goal, and where the
  robot, a disc, would first touch the trap's frame driving that segment.

Field walls are not part of any pocket: which stretch of a wall would close a pocket is not
well defined (the whole wall turns every obstacle that touches it into a huge pocket). A
region closed by a wall is HVFF's survey's concern (:mod:`hvff_gym.planning.minima`, the VFF
field's stall basins), which sees every shape of trap, not only pockets on the line of sight.
Pure geometry over a :class:`~hvff_gym.planning.scene.Scene` (shapely and numpy).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring, unary_union

from hvff_gym.planning import clusters
from hvff_gym.planning.scene import Scene
from hvff_gym.planning.visibility import (
    EPS_M,
    Point2,
    as_point,
    check_point,
    lines_in,
    polygons_in,
)


@dataclass(frozen=True)
class Pocket:
    """A concave pocket of a known obstacle or group: an area prone to local minima.

    Attributes:
        polygon: The pocket: the convex hull of the obstacle (group) minus the obstacle.
        mouth: The mouth ``(p, p')`` (Section 4.1.2.2, Steps 1-2): the ends of the stretch of
            the pocket's boundary that lies on the hull boundary, i.e. the corners of the
            obstacle that frame the entry; ordered by x, then y.
        obstacle_indices: Indices into the scene's obstacles of the obstacles framing it.
        depth_m: Largest distance of a pocket point from the mouth segment [m].
        frame: The solid that frames it: those obstacles joined, with gaps narrower than the
            robot's diameter filled.
    """

    polygon: Polygon
    mouth: tuple[Point2, Point2]
    obstacle_indices: tuple[int, ...]
    depth_m: float
    frame: BaseGeometry = field(repr=False, compare=False)

    @property
    def mouth_width_m(self) -> float:
        """Length of the mouth ``p-p'`` [m]."""
        return math.dist(*self.mouth)

    @property
    def mouth_line(self) -> LineString:
        """The mouth as a shapely segment."""
        return LineString(self.mouth)


def _group_solid(polys: Sequence[Polygon], radius_m: float) -> BaseGeometry:
    """The members joined, with a bridge over every gap narrower than the robot's diameter
    (``2 * radius_m``) between members that do not overlap.

    A bridge is the convex hull of the parts of each member within ``gap + radius`` of the
    other: it fills the gap (which the robot cannot pass) and nothing the robot's centre could
    reach by more than about a radius. Members that overlap or share an edge need none, so
    their union stays exact (the mouth ends are then exact obstacle vertices). Members a
    diameter or more apart get no bridge even when the group joins them through others: the
    robot passes between them. Only the pairs whose boxes come that close are looked at
    (:func:`~hvff_gym.planning.clusters.near_pairs`), and the union is taken once.
    """
    diameter = 2.0 * radius_m
    pairs = np.asarray(clusters.near_pairs(polys, diameter), dtype=np.intp).reshape(-1, 2)
    members = np.asarray(polys, dtype=object)
    a, b = members[pairs[:, 0]], members[pairs[:, 1]]
    # Pair by pair, as one shapely call per step over all pairs (the same GEOS operations).
    gap = shapely.distance(a, b)
    close = gap < diameter
    a, b, gap = a[close], b[close], gap[close]
    common = shapely.intersection(a, b)
    apart = ~((shapely.area(common) > 0.0) | (shapely.length(common) > 0.0))
    a, b, reach = a[apart], b[apart], gap[apart] + radius_m
    # (quad_segs=16: BaseGeometry.buffer's default.) The hull of the two near parts is that
    # of their points: no union needed (a and b do not overlap, so it would add none).
    near = shapely.geometrycollections(
        np.stack(
            [
                shapely.intersection(a, shapely.buffer(b, reach, quad_segs=16)),
                shapely.intersection(b, shapely.buffer(a, reach, quad_segs=16)),
            ],
            axis=1,
        )
    )
    return unary_union([*polys, *shapely.convex_hull(near).tolist()])


def _pockets_of(
    hull: Polygon,
    solid: BaseGeometry,
    indices: tuple[int, ...],
    min_depth_m: float,
    min_mouth_m: float,
) -> list[Pocket]:
    hull_ring = hull.exterior
    out: list[Pocket] = []
    for comp in polygons_in(hull.difference(solid)):
        if comp.area < EPS_M:
            continue
        shared = lines_in(comp.exterior.intersection(hull_ring.buffer(EPS_M, quad_segs=1)))
        if not shared:
            continue  # an enclosed hole: no mouth, the robot cannot get in
        merged = lines_in(shapely.line_merge(MultiLineString(shared)))
        # A pocket meets the hull boundary in one stretch (p to p'); should float noise
        # split it, the longest stretch is the mouth.
        mouth_run = max(merged, key=lambda g: g.length)
        # The tolerance band clips the stretch a hair short: its ends are pocket vertices.
        corners = np.asarray(comp.exterior.coords)
        p, q = (
            as_point(corners[np.argmin(np.hypot(*(corners - np.asarray(end)).T))])
            for end in (mouth_run.coords[0], mouth_run.coords[-1])
        )
        if math.dist(p, q) < min_mouth_m:
            continue
        mouth = LineString([p, q])
        depth = max(mouth.distance(Point(c)) for c in comp.exterior.coords)
        if depth < min_depth_m:
            continue
        out.append(
            Pocket(
                polygon=comp,
                mouth=(min(p, q), max(p, q)),
                obstacle_indices=indices,
                depth_m=float(depth),
                frame=solid,
            )
        )
    return out


def find_pockets(
    scene: Scene, min_depth_m: float | None = None, min_mouth_m: float | None = None
) -> tuple[Pocket, ...]:
    """The concave pockets of a scene's obstacles (the paper's Step II, Section 5, done by
    machine: :func:`hvff_gym.policies.hvff.survey.find_pockets` on the known map).

    For every group of obstacles closer than a robot diameter to each other
    (:func:`~hvff_gym.planning.clusters.obstacle_groups`), the pockets are the parts of the
    group's convex hull outside the group (Fig. 3b's V of two touching bars is a pocket of the
    pair, neither bar has one). So
    that a pocket nested in a bigger one is found too (a U hanging under a barrier, SPSet05),
    the hull of each member of a group is also cut by the whole group; a pocket found both
    ways is reported once, as the group's.

    Slivers are ignored: a pocket whose mouth is narrower than ``min_mouth_m`` (default the
    robot diameter: the robot cannot enter it, to VFF it is a flat face) or whose depth is below
    ``min_depth_m`` (default the robot radius: the robot's centre cannot get past the mouth
    line, so nothing can hold it there). Field walls never close a pocket (see the module
    docstring).

    Args:
        scene: The obstacles (e.g. ``KnownMap.scene()``: the known ones) and robot radius.
        min_depth_m: Least depth of a pocket [m] (default the robot radius).
        min_mouth_m: Least width of a mouth [m] (default the robot diameter).

    Returns:
        The pockets, sorted by their smallest obstacle index, then by mouth.
    """
    r = scene.robot_radius_m
    min_depth = r if min_depth_m is None else min_depth_m
    min_mouth = 2.0 * r if min_mouth_m is None else min_mouth_m
    polys = list(scene.obstacles)
    found: list[Pocket] = []
    for group in clusters.obstacle_groups(polys, 2.0 * r):
        solid = _group_solid([polys[i] for i in group], r)
        group_hull = unary_union([polys[i] for i in group]).convex_hull
        group_pockets = _pockets_of(group_hull, solid, group, min_depth, min_mouth)
        found.extend(group_pockets)
        if len(group) == 1:
            continue
        for i in group:
            hull = polys[i].convex_hull
            if hull.area - polys[i].area < EPS_M:
                continue  # convex: the solid covers its hull, no pocket of area EPS_M is left
            for pocket in _pockets_of(hull, solid, (i,), min_depth, min_mouth):
                if not any(
                    pocket.polygon.symmetric_difference(g.polygon).area < 1e-6 * pocket.polygon.area
                    for g in group_pockets
                ):
                    found.append(pocket)
    return tuple(sorted(found, key=lambda k: (min(k.obstacle_indices), k.mouth)))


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


def robot_trapped_inside(pocket: Pocket, robot: Point2, goal: Point2) -> bool:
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


def trapping(crossing: MouthCrossing) -> bool:
    """Whether a mouth crossing is a trap: the line of sight goes in and meets the frame."""
    return crossing.entering and crossing.blocked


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
    if any(trapping(c) for c in mouth_crossings(pockets, o, g)):
        return 1
    return int(any(robot_trapped_inside(k, o, g) for k in pockets))


def pocket_containing(pockets: Sequence[Pocket], point: Sequence[float]) -> Pocket | None:
    """The first pocket that contains ``point`` (its closure), or ``None``."""
    p = Point(check_point("point", point))
    return next((k for k in pockets if k.polygon.intersects(p)), None)


@dataclass(frozen=True)
class LineOfSightTrap:
    """A trap on the straight drive from a start to a goal, as the robot would meet it.

    Attributes:
        pocket: The pocket the drive runs into (:func:`line_of_sight_index` is 1 for it).
        contact_xy: Where the robot's centre is when the robot (a disc) driving the segment
            first touches the obstacles framing the pocket [m].
        travel_in_pocket_m: How far the centre has driven past the mouth (from inside the
            pocket: from the start) when it touches them [m]; 0 if it touches a frame
            corner before it crosses the mouth.
        obstacle_indices: Indices (into the scene's obstacles) framing the pocket.
    """

    pocket: Pocket = field(repr=False, compare=False)
    contact_xy: Point2
    travel_in_pocket_m: float
    obstacle_indices: tuple[int, ...]


def line_of_sight_trap(scene: Scene, start_xy: Point2, goal_xy: Point2) -> LineOfSightTrap | None:
    """The trap that a robot driving straight from ``start_xy`` to ``goal_xy`` runs into:
    the nearest pocket of ``scene`` for which ``I_LS`` (:func:`line_of_sight_index`) fires.

    Returns:
        ``None`` if ``I_LS`` is 0: the drive crosses no pocket's mouth into its frame and
        does not start inside one.
    """
    start = check_point("start", start_xy)
    goal = check_point("goal", goal_xy)
    sight = LineString([start, goal])
    pockets = find_pockets(scene)
    entries = [
        (c.distance_m, c.pocket) for c in mouth_crossings(pockets, start, goal) if trapping(c)
    ]
    entries += [(0.0, k) for k in pockets if robot_trapped_inside(k, start, goal)]
    if not entries:
        return None
    s_mouth, pocket = min(entries, key=lambda e: e[0])
    hit = sight.intersection(pocket.frame.buffer(scene.robot_radius_m))
    s_contact = min(sight.project(Point(c)) for c in shapely.get_coordinates(hit))
    contact = as_point(sight.interpolate(s_contact).coords[0])
    return LineOfSightTrap(
        pocket=pocket,
        contact_xy=contact,
        travel_in_pocket_m=max(0.0, float(s_contact - s_mouth)),
        obstacle_indices=pocket.obstacle_indices,
    )
