"""The map side of HVFF: pockets, virtual obstacles, narrow openings and virtual goals.

Everything here reads a :class:`~hvff_gym.known_map.KnownMap` (field bounds, *known*
obstacles, robot diameter) and nothing else, so it never sees the unknown obstacles. It is
pure geometry (shapely and numpy); the policy that drives with it lives elsewhere.

The paper's pieces and where they are:

* Step II (Section 5), the areas prone to local minima: :func:`find_pockets` returns the
  concave pockets of each known obstacle and of each group of obstacles closer to each other
  than the robot's diameter (Fig. 3b: two touching bars make a V). A pocket is the convex hull
  minus the obstacle; its mouth ``p-p'`` is the hull edge that closes it (Section 4.1.2.2,
  Steps 1-2).
* Step III and the VOC (Sections 4.1.1-4.1.2): :func:`mouth_crossings` is the test of Steps
  3-4 (does ``o-o'`` cross ``p-p'``?), :func:`line_of_sight_index` is ``I_LS`` and
  :func:`place_virtual_obstacle` is Step 5.
* ``T_nso`` (Section 4.1.4.1): :func:`find_narrow_openings` and
  :func:`narrow_opening_index`.
* The VGC (Sections 4.1.3-4.1.4.2): :class:`~hvff_gym.visibility.VisibilityGraph` and
  :func:`virtual_goal_chain`. A shortest path on the visibility graph of the inflated known
  obstacles is the backtracking chain of the paper with every condition met at once: each
  virtual goal is next to an obstacle vertex at clearance ``d`` (a node of the graph), each
  sees the one before it, the first sees the real goal (``V_rg``, the path's edges), and the
  robot sees the last one placed (``V_mr = 0``, the path's first edge). Being shortest, it
  needs no virtual goal that could be skipped.

Field walls are not part of any pocket: which stretch of a wall would close a pocket is not
well defined (the whole wall turns every obstacle that touches it into a huge pocket), and the
exit of a region closed by a wall is an opening between an obstacle and the wall, which
:func:`find_narrow_openings` does look at. The visibility graph does include the walls.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring, unary_union

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.visibility import (
    EPS_M,
    FreeSpace,
    Point2,
    VisibilityGraph,
    as_point,
    check_point,
    lines_in,
    polygons_in,
)

Placement = Literal["robot", "mouth"]
"""Where the virtual obstacle goes on the line of sight (Section 4.1.1): ``"robot"`` right next
to the robot (the paper's choice, Figs. 3a-3b), ``"mouth"`` at the crossing with ``p-p'`` (the
farthest the paper allows)."""

_PLACEMENTS: tuple[Placement, ...] = ("robot", "mouth")

NARROW_OPENING_MAX_DIAMETERS = 3.0
"""Default upper bound of a narrow opening's width, in robot diameters. A gap this narrow
leaves the robot's centre at most one diameter from each side, where the repulsion of both
sides is strong enough to stop VFF (Section 4.1.4.1: "the orifice is wide enough [but] the
robot might still find it difficult to maneuver its way unaided")."""



# ------------------------------------------------------------------------------ helpers








def _segment(a: Point2, b: Point2) -> LineString:
    return LineString([a, b])




# ------------------------------------------------------------------------------ Step II


@dataclass(frozen=True)
class Pocket:
    """A concave pocket of a known obstacle or group: an area prone to local minima.

    Attributes:
        polygon: The pocket: the convex hull of the obstacle (group) minus the obstacle.
        mouth: The mouth ``(p, p')`` (Section 4.1.2.2, Steps 1-2): the ends of the stretch of
            the pocket's boundary that lies on the hull boundary, i.e. the corners of the
            obstacle that frame the entry; ordered by x, then y.
        obstacle_indices: Indices into ``known_map.obstacles`` of the obstacles framing it.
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


def obstacle_groups(known_map: KnownMap, gap_m: float | None = None) -> list[tuple[int, ...]]:
    """Known obstacles grouped by gaps narrower than ``gap_m`` (default the robot diameter).

    The robot cannot pass between members of a group, so to VFF a group is one obstacle.
    Groups are sorted by their smallest index; indices refer to ``known_map.obstacles``.
    """
    link = known_map.robot_diameter_m if gap_m is None else gap_m
    polys = [o.polygon for o in known_map.obstacles]
    parent = list(range(len(polys)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in itertools.combinations(range(len(polys)), 2):
        if polys[i].distance(polys[j]) < link:
            parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(len(polys)):
        groups.setdefault(find(i), []).append(i)
    return sorted((tuple(sorted(g)) for g in groups.values()), key=min)


def _group_solid(polys: Sequence[Polygon], radius_m: float) -> BaseGeometry:
    """The members joined, with a bridge over every gap between members that do not overlap.

    A bridge is the convex hull of the parts of each member within ``gap + radius`` of the
    other: it fills the gap (which the robot cannot pass) and nothing the robot's centre could
    reach by more than about a radius. Members that overlap or share an edge need none, so
    their union stays exact (the mouth ends are then exact obstacle vertices).
    """
    parts: list[BaseGeometry] = list(polys)
    for a, b in itertools.combinations(polys, 2):
        common = a.intersection(b)
        if common.area > 0.0 or common.length > 0.0:
            continue
        reach = a.distance(b) + radius_m
        near = unary_union([a.intersection(b.buffer(reach)), b.intersection(a.buffer(reach))])
        parts.append(near.convex_hull)
    return unary_union(parts)


def _pockets_of(hull: Polygon, solid: BaseGeometry, indices: tuple[int, ...],
                min_depth_m: float, min_mouth_m: float) -> list[Pocket]:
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
        p, q = (as_point(corners[np.argmin(np.hypot(*(corners - np.asarray(end)).T))])
                for end in (mouth_run.coords[0], mouth_run.coords[-1]))
        if math.dist(p, q) < min_mouth_m:
            continue
        mouth = LineString([p, q])
        depth = max(mouth.distance(Point(c)) for c in comp.exterior.coords)
        if depth < min_depth_m:
            continue
        out.append(Pocket(polygon=comp, mouth=(min(p, q), max(p, q)), obstacle_indices=indices,
                          depth_m=float(depth), frame=solid))
    return out


def find_pockets(known_map: KnownMap, min_depth_m: float | None = None,
                 min_mouth_m: float | None = None) -> tuple[Pocket, ...]:
    """Step II (Section 5): the concave pockets of the known obstacles, automatically.

    For every group of known obstacles closer than a robot diameter to each other
    (:func:`obstacle_groups`), the pockets are the parts of the group's convex hull outside the
    group (Fig. 3b's V of two touching bars is a pocket of the pair, neither bar has one). So
    that a pocket nested in a bigger one is found too (a U hanging under a barrier, SPSet05),
    the hull of each member of a group is also cut by the whole group; a pocket found both
    ways is reported once, as the group's.

    Slivers are ignored: a pocket whose mouth is narrower than ``min_mouth_m`` (default the
    robot diameter: the robot cannot enter it, to VFF it is a flat face) or whose depth is below
    ``min_depth_m`` (default the robot radius: the robot's centre cannot get past the mouth
    line, so nothing can hold it there). Field walls never close a pocket (see the module
    docstring).

    Returns:
        The pockets, sorted by their smallest obstacle index, then by mouth.
    """
    r = known_map.robot_radius_m
    min_depth = r if min_depth_m is None else min_depth_m
    min_mouth = known_map.robot_diameter_m if min_mouth_m is None else min_mouth_m
    polys = [o.polygon for o in known_map.obstacles]
    found: list[Pocket] = []
    for group in obstacle_groups(known_map):
        solid = _group_solid([polys[i] for i in group], r)
        group_hull = unary_union([polys[i] for i in group]).convex_hull
        group_pockets = _pockets_of(group_hull, solid, group, min_depth, min_mouth)
        found.extend(group_pockets)
        if len(group) == 1:
            continue
        for i in group:
            for pocket in _pockets_of(polys[i].convex_hull, solid, (i,), min_depth, min_mouth):
                if not any(pocket.polygon.symmetric_difference(g.polygon).area
                           < 1e-6 * pocket.polygon.area for g in group_pockets):
                    found.append(pocket)
    return tuple(sorted(found, key=lambda k: (min(k.obstacle_indices), k.mouth)))


def pocket_containing(pockets: Sequence[Pocket], point: Sequence[float]) -> Pocket | None:
    """The first pocket that contains ``point`` (its closure), or ``None``."""
    p = Point(check_point("point", point))
    return next((k for k in pockets if k.polygon.intersects(p)), None)


# ------------------------------------------------------------------------------ Step III, VOC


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


def mouth_crossings(pockets: Sequence[Pocket], robot: Sequence[float],
                    goal: Sequence[float]) -> tuple[MouthCrossing, ...]:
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
            substring(sight, s + EPS_M, sight.length))
        out.append(MouthCrossing(pocket=pocket, point=point, distance_m=float(s),
                                 entering=_enters(pocket, o, g), blocked=bool(blocked)))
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
    return hit.length > 0.0 or any(min(math.dist(as_point(c), m) for m in pocket.mouth) >= EPS_M
                                   for c in shapely.get_coordinates(hit))


def line_of_sight_index(pockets: Sequence[Pocket], robot: Sequence[float],
                        goal: Sequence[float]) -> int:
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


@dataclass(frozen=True)
class VirtualObstacle:
    """A virtual obstacle on the line of sight (Section 4.1.2.2, Step 5).

    Attributes:
        centre: Its centre, on the robot-goal segment [m].
        segment: Its extent, a segment ``(a, b)`` [m]: for ``"robot"`` perpendicular to the
            line of sight and centred on it; for ``"mouth"`` the mouth ``p-p'`` itself, the
            "new line that closes the edges of the obstacles that frame the local minimum
            trap" (Section 4.1.1).
        placement: ``"robot"`` or ``"mouth"`` (see :data:`Placement`).
        pocket: The pocket it seals off.
    """

    centre: Point2
    segment: tuple[Point2, Point2]
    placement: Placement
    pocket: Pocket = field(repr=False)

    @property
    def line(self) -> LineString:
        """The extent as a shapely segment."""
        return LineString(self.segment)


def place_virtual_obstacle(known_map: KnownMap, robot: Sequence[float], goal: Sequence[float],
                           pocket: Pocket, placement: Placement = "robot",
                           offset_m: float | None = None,
                           half_width_m: float | None = None) -> VirtualObstacle:
    """Step 5 of Section 4.1.2.2: the virtual obstacle that keeps the robot out of ``pocket``.

    With ``placement="robot"`` (the paper's choice) it is a segment across the line of sight,
    ``offset_m`` ahead of the robot's centre (default one robot diameter: its front plus half
    a diameter) and ``half_width_m`` to either side (default one diameter, so the robot's
    whole swept width is blocked with half a diameter to spare). It never goes past the mouth:
    "the intersection of the line of sight [...] with this new line represents the farthest
    location the virtual obstacle can be placed" (Section 4.1.1). With ``"mouth"`` it is the
    mouth ``p-p'``, centred at the crossing.

    Raises:
        ValueError: for an unknown ``placement``, or if the robot-goal segment does not cross
            the pocket's mouth (no virtual obstacle is called for).
    """
    if placement not in _PLACEMENTS:
        raise ValueError(f"placement must be one of {_PLACEMENTS}, got {placement!r}")
    o = check_point("robot", robot)
    g = check_point("goal", goal)
    if o == g:
        raise ValueError(f"robot and goal coincide at {o}: there is no line of sight")
    crossing = [c for c in mouth_crossings([pocket], o, g) if c.entering]
    inside = _robot_trapped_inside(pocket, o, g)
    if not crossing and not (inside and placement == "robot"):
        hint = " (the robot is already inside it: only placement='robot' applies)" if inside \
            else ""
        raise ValueError(f"the robot-goal segment {o} -> {g} does not cross the mouth "
                         f"{pocket.mouth} of the pocket of obstacles {pocket.obstacle_indices} "
                         f"going in{hint}; check I_LS (line_of_sight_index) before placing a "
                         f"virtual obstacle")
    if placement == "mouth":
        return VirtualObstacle(centre=crossing[0].point, segment=pocket.mouth,
                               placement=placement, pocket=pocket)
    dia = known_map.robot_diameter_m
    offset = dia if offset_m is None else offset_m
    half = dia if half_width_m is None else half_width_m
    if not (offset >= 0.0 and half > 0.0):
        raise ValueError(f"offset_m must be >= 0 and half_width_m > 0, got {offset_m!r}, "
                         f"{half_width_m!r}; leave them None for one robot diameter")
    length = math.dist(o, g)
    ux, uy = (g[0] - o[0]) / length, (g[1] - o[1]) / length
    s = min(offset, crossing[0].distance_m) if crossing else offset
    cx, cy = o[0] + s * ux, o[1] + s * uy
    a = (cx - half * uy, cy + half * ux)
    b = (cx + half * uy, cy - half * ux)
    return VirtualObstacle(centre=(cx, cy), segment=(a, b), placement=placement, pocket=pocket)


# ------------------------------------------------------------------------------ T_nso


@dataclass(frozen=True)
class NarrowOpening:
    """A gap between two known obstacles, or a known obstacle and a wall, that the robot fits
    through but VFF may not (Section 4.1.4.1).

    Attributes:
        segment: The opening ``(a, b)`` [m]: the shortest segment from one side to the other.
        width_m: Its length [m].
        obstacle_indices: Indices into ``known_map.obstacles``: two, or one for a wall gap.
        wall: ``"left"``, ``"right"``, ``"bottom"`` or ``"top"`` for a gap to that wall, else
            ``None``.
    """

    segment: tuple[Point2, Point2]
    width_m: float
    obstacle_indices: tuple[int, ...]
    wall: str | None = None

    @property
    def line(self) -> LineString:
        """The opening as a shapely segment."""
        return LineString(self.segment)


def find_narrow_openings(known_map: KnownMap,
                         max_width_m: float | None = None) -> tuple[NarrowOpening, ...]:
    """The narrow openings of the known map, for ``T_nso`` (Section 4.1.4.1).

    An opening is the shortest segment between two known obstacles, or between a known
    obstacle and a wall, whose length is above the robot diameter (the robot fits) and at most
    ``max_width_m`` (default :data:`NARROW_OPENING_MAX_DIAMETERS` robot diameters) and that no
    third known obstacle blocks. Between two parallel faces every cross-section is a shortest
    segment; shapely picks one, and since a path through the gap crosses every cross-section,
    any one serves for :func:`narrow_opening_index`.
    """
    dia = known_map.robot_diameter_m
    top = NARROW_OPENING_MAX_DIAMETERS * dia if max_width_m is None else max_width_m
    polys = [o.polygon for o in known_map.obstacles]
    w, h = known_map.size_m
    walls = {"left": LineString([(0, 0), (0, h)]), "right": LineString([(w, 0), (w, h)]),
             "bottom": LineString([(0, 0), (w, 0)]), "top": LineString([(0, h), (w, h)])}
    candidates: list[tuple[BaseGeometry, BaseGeometry, tuple[int, ...], str | None]] = [
        (polys[i], polys[j], (i, j), None) for i, j in itertools.combinations(range(len(polys)), 2)]
    candidates += [(polys[i], line, (i,), name) for i in range(len(polys))
                   for name, line in walls.items()]
    out: list[NarrowOpening] = []
    for a, b, indices, wall in candidates:
        gap = a.distance(b)
        if not dia < gap <= top:
            continue
        seg = shapely.shortest_line(a, b)
        others = [polys[k] for k in range(len(polys)) if k not in indices]
        if any(o.distance(seg) < EPS_M for o in others):  # a third obstacle closes it
            continue
        p, q = (as_point(c) for c in seg.coords)
        out.append(NarrowOpening(segment=(p, q), width_m=float(gap), obstacle_indices=indices,
                                 wall=wall))
    return tuple(out)


def narrow_opening_crossings(openings: Sequence[NarrowOpening], robot: Sequence[float],
                             goal: Sequence[float]) -> tuple[NarrowOpening, ...]:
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


def narrow_opening_index(openings: Sequence[NarrowOpening], robot: Sequence[float],
                         goal: Sequence[float]) -> int:
    """``T_nso`` (Section 4.1.4.1): 1 if robot and goal are on opposite sides of a narrow
    opening, i.e. the robot-goal segment passes through one, else 0."""
    return int(bool(narrow_opening_crossings(openings, robot, goal)))


# ------------------------------------------------------------------------------ VGC


@dataclass(frozen=True)
class VirtualGoalChain:
    """Virtual goals leading the robot around the known obstacles (Section 4.1.4.2).

    Attributes:
        robot: The robot position the chain starts from [m].
        goal: The real goal [m].
        virtual_goals: The virtual goals in the order the robot visits them (the last one
            placed by the paper's backtracking first); empty if the goal is in sight.
        clearance_m: The clearance ``d`` every virtual goal keeps from every known obstacle
            and wall [m].
    """

    robot: Point2
    goal: Point2
    virtual_goals: tuple[Point2, ...]
    clearance_m: float

    @property
    def path(self) -> tuple[Point2, ...]:
        """``(robot, *virtual_goals, goal)``."""
        return (self.robot, *self.virtual_goals, self.goal)

    @property
    def length_m(self) -> float:
        """Length of :attr:`path` [m]."""
        return float(sum(math.dist(a, b) for a, b in itertools.pairwise(self.path)))


def virtual_goal_chain(graph: VisibilityGraph, robot: Sequence[float],
                       goal: Sequence[float]) -> VirtualGoalChain | None:
    """The virtual goals of Section 4.1.4.2 from ``robot`` to ``goal``, or ``None``.

    Backtracking from the goal (Step 3), each virtual goal is placed next to a vertex of the
    obstacle in the way at clearance ``d`` (Step 4), visible from the one before it (``V_rg``),
    until the robot sees the last one placed (``V_mr = 0``). The shortest path on ``graph``
    meets each condition (see the module docstring). ``None`` if the graph joins no path,
    e.g. the goal is walled off at the graph's clearance; a graph with a smaller
    ``clearance_m`` (down to the robot radius) may then find one.
    """
    path = graph.shortest_path(robot, goal)
    if path is None:
        return None
    return VirtualGoalChain(robot=path[0], goal=path[-1], virtual_goals=tuple(path[1:-1]),
                            clearance_m=graph.clearance_m)


# ------------------------------------------------------------------------------ checks on a map

_FREE_SPACE_CACHE: dict[tuple[object, ...], FreeSpace] = {}


def _free_space(known_map: KnownMap) -> FreeSpace:
    key = (known_map.size_m, known_map.obstacles, known_map.robot_diameter_m)
    space = _FREE_SPACE_CACHE.get(key)
    if space is None:
        if len(_FREE_SPACE_CACHE) > 64:  # a benchmark sweeping many maps: bound the memory
            _FREE_SPACE_CACHE.clear()
        space = _FREE_SPACE_CACHE[key] = FreeSpace.from_known_map(known_map)
    return space


def is_visible(known_map: KnownMap, a: Sequence[float], b: Sequence[float]) -> bool:
    """Whether the segment ``a-b`` keeps the robot radius from every known obstacle and wall
    (see :meth:`FreeSpace.is_visible`; the free space is built once per map and cached)."""
    return _free_space(known_map).is_visible(a, b)


def clearance(known_map: KnownMap, p: Sequence[float], include_walls: bool = False) -> float:
    """Distance from ``p`` to the nearest known obstacle [m] (``inf`` if there is none); with
    ``include_walls`` also to the walls."""
    return _free_space(known_map).clearance(p, include_walls)
