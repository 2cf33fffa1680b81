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
* The VGC (Sections 4.1.3-4.1.4.2): :class:`VisibilityGraph` and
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
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points, substring, unary_union

from hvff_gym.known_map import KnownMap

Point2 = tuple[float, float]
"""A point ``(x, y)`` [m]."""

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

VIRTUAL_GOAL_CLEARANCE_DIAMETERS = 1.0
"""Default clearance ``d`` of a virtual goal from every known obstacle and wall, in robot
diameters. The paper asks ``d >= 0.5 dia_robot`` (Section 4.1.4.2), the least at which the robot
fits; at exactly that the robot touches the obstacle when it stands on the virtual goal, and
VFF's repulsion pushes it off before it gets there. One diameter leaves half a diameter
between the robot's edge and the obstacle."""

_EPS_M = 1e-6  # geometric tolerance [m]: far below any robot, far above float noise at 1 km
_NODE_QUAD_SEGS = 2  # arc vertices every 45 deg around an inflated obstacle's corners
_BLOCK_QUAD_SEGS = 16  # radius inflation: within 0.2 % of the radius of a true disc


# ------------------------------------------------------------------------------ helpers


def _xy(p: Sequence[float]) -> Point2:
    return (float(p[0]), float(p[1]))


def _polygons(geom: BaseGeometry) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def _lines(geom: BaseGeometry) -> list[LineString]:
    if geom.is_empty:
        return []
    if isinstance(geom, LineString):
        return [geom]
    out: list[LineString] = []
    for g in getattr(geom, "geoms", []):
        out.extend(_lines(g))
    return out


def _segment(a: Point2, b: Point2) -> LineString:
    return LineString([a, b])


def _check_point(label: str, p: Sequence[float]) -> Point2:
    try:
        x, y = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"{label} must be a point (x, y) in metres, got {p!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)) or len(p) != 2:
        raise ValueError(f"{label} must be a finite point (x, y) in metres, got {p!r}")
    return (x, y)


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
    for comp in _polygons(hull.difference(solid)):
        if comp.area < _EPS_M:
            continue
        shared = _lines(comp.exterior.intersection(hull_ring.buffer(_EPS_M, quad_segs=1)))
        if not shared:
            continue  # an enclosed hole: no mouth, the robot cannot get in
        merged = _lines(shapely.line_merge(MultiLineString(shared)))
        # A pocket meets the hull boundary in one stretch (p to p'); should float noise
        # split it, the longest stretch is the mouth.
        mouth_run = max(merged, key=lambda g: g.length)
        # The tolerance band clips the stretch a hair short: its ends are pocket vertices.
        corners = np.asarray(comp.exterior.coords)
        p, q = (_xy(corners[np.argmin(np.hypot(*(corners - np.asarray(end)).T))])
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
    p = Point(_check_point("point", point))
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
    o = _check_point("robot", robot)
    g = _check_point("goal", goal)
    sight = _segment(o, g) if o != g else LineString([o, o])
    out: list[MouthCrossing] = []
    for pocket in pockets:
        hit = sight.intersection(pocket.mouth_line)
        if hit.is_empty:
            continue
        s = min(sight.project(Point(c)) for c in shapely.get_coordinates(hit))
        point = _xy(sight.interpolate(s).coords[0])
        # Past the crossing (by 1 um, so that grazing the mouth's own corner does not count),
        # does the line of sight meet the obstacles framing the pocket?
        blocked = sight.length - s > _EPS_M and pocket.frame.intersects(
            substring(sight, s + _EPS_M, sight.length))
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
    if not pocket.polygon.buffer(-_EPS_M).contains(Point(robot)):
        return False
    hit = LineString([robot, goal]).intersection(pocket.frame)
    if hit.is_empty:
        return False
    # Leaving exactly through a corner of the mouth grazes the frame in a point: not blocked.
    return hit.length > 0.0 or any(min(math.dist(_xy(c), m) for m in pocket.mouth) >= _EPS_M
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
    o = _check_point("robot", robot)
    g = _check_point("goal", goal)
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
    o = _check_point("robot", robot)
    g = _check_point("goal", goal)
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
        if any(o.distance(seg) < _EPS_M for o in others):  # a third obstacle closes it
            continue
        p, q = (_xy(c) for c in seg.coords)
        out.append(NarrowOpening(segment=(p, q), width_m=float(gap), obstacle_indices=indices,
                                 wall=wall))
    return tuple(out)


def narrow_opening_crossings(openings: Sequence[NarrowOpening], robot: Sequence[float],
                             goal: Sequence[float]) -> tuple[NarrowOpening, ...]:
    """The openings the robot-goal segment passes through (robot and goal on opposite sides)."""
    o = _check_point("robot", robot)
    g = _check_point("goal", goal)
    sight = _segment(o, g)
    out = []
    for opening in openings:
        hit = shapely.get_coordinates(sight.intersection(opening.line))
        # Meeting the opening only at an end means touching an obstacle, not passing through.
        if any(min(math.dist(_xy(c), e) for e in opening.segment) > _EPS_M for c in hit):
            out.append(opening)
    return tuple(out)


def narrow_opening_index(openings: Sequence[NarrowOpening], robot: Sequence[float],
                         goal: Sequence[float]) -> int:
    """``T_nso`` (Section 4.1.4.1): 1 if robot and goal are on opposite sides of a narrow
    opening, i.e. the robot-goal segment passes through one, else 0."""
    return int(bool(narrow_opening_crossings(openings, robot, goal)))


# ------------------------------------------------------------------------------ VGC


class FreeSpace:
    """Obstacles and walls of a field, with the segment and clearance checks of the VGC.

    A segment is visible when it keeps the robot radius from every obstacle and wall: it
    misses the obstacles inflated by the radius (minus 1 um, so that touching is allowed;
    the round inflation is within 0.2 % of the radius) and stays that far inside the walls.

    Args:
        obstacles: The obstacles (polygons); HVFF passes the known ones only.
        size_m: Field size ``(W, H)`` [m]; the rectangle ``[0, W] x [0, H]`` is walled.
        robot_radius_m: Robot radius [m].

    Raises:
        ValueError: for a non-positive size or radius.
    """

    def __init__(self, obstacles: Sequence[Polygon], size_m: tuple[float, float],
                 robot_radius_m: float) -> None:
        w, h = float(size_m[0]), float(size_m[1])
        if not (w > 0.0 and h > 0.0 and math.isfinite(w) and math.isfinite(h)):
            raise ValueError(f"size_m must be two finite numbers > 0, got {size_m!r}")
        if not (robot_radius_m > 0.0 and math.isfinite(robot_radius_m)):
            raise ValueError(f"robot_radius_m must be a finite number > 0, got "
                             f"{robot_radius_m!r}")
        self.size_m = (w, h)
        self.robot_radius_m = float(robot_radius_m)
        self.obstacles: BaseGeometry = unary_union(list(obstacles))
        pad = max(w, h)  # the frame reaches far beyond any inflation we take of it
        self.walls: BaseGeometry = box(-pad, -pad, w + pad, h + pad).difference(
            box(0.0, 0.0, w, h))
        self.solid: BaseGeometry = unary_union([self.obstacles, self.walls])
        self.blocked: BaseGeometry = self.solid.buffer(self.robot_radius_m - _EPS_M,
                                                       quad_segs=_BLOCK_QUAD_SEGS)
        shapely.prepare(self.solid)
        shapely.prepare(self.blocked)

    @classmethod
    def from_known_map(cls, known_map: KnownMap) -> FreeSpace:
        """The free space of ``known_map``'s known obstacles."""
        return cls([o.polygon for o in known_map.obstacles], known_map.size_m,
                   known_map.robot_radius_m)

    def is_visible(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Whether the segment ``a-b`` keeps the robot radius from every obstacle and wall.

        An end point closer than the radius to an obstacle or wall (a robot pressed against
        it) does not make every segment from it invisible: it is first pushed straight out,
        away from the nearest obstacle point, to the radius (+ 1 um).
        """
        pa = _check_point("a", a)
        pb = _check_point("b", b)
        return bool(self.visible_from(pa, np.array([pb], dtype=np.float64))[0])

    def clearance(self, p: Sequence[float], include_walls: bool = False) -> float:
        """Distance from ``p`` to the nearest obstacle [m] (0 inside one, ``inf`` if there is
        none); with ``include_walls`` also to the field walls."""
        q = Point(_check_point("p", p))
        if include_walls:
            return float(self.solid.distance(q))
        return float(self.obstacles.distance(q)) if not self.obstacles.is_empty else math.inf

    def pushed_out(self, p: Point2) -> Point2:
        """``p`` itself if it keeps the robot radius from everything, else the point at the
        radius (+ 1 um) straight out from the nearest obstacle or wall point (``p`` itself if
        it is inside an obstacle, where "out" is undefined)."""
        gap = self.solid.distance(Point(p))
        if gap >= self.robot_radius_m or gap <= 0.0:
            return p
        near = nearest_points(self.solid, Point(p))[0]
        ux, uy = (p[0] - near.x) / gap, (p[1] - near.y) / gap
        out = self.robot_radius_m + _EPS_M
        return (near.x + out * ux, near.y + out * uy)

    def visible_from(self, a: Point2, targets: npt.NDArray[np.float64],
                     targets_clear: bool = False) -> npt.NDArray[np.bool_]:
        """Visibility of each row of ``targets`` ``(N, 2)`` from ``a``, vectorised.

        ``targets_clear=True`` promises that every target keeps the robot radius (graph
        nodes do), which skips their clearance test.
        """
        if len(targets) == 0:
            return np.zeros(0, dtype=bool)
        ends = np.array(targets, dtype=np.float64)
        if not targets_clear:
            ends = np.array([self.pushed_out(_xy(e)) for e in ends], dtype=np.float64)
        start = np.broadcast_to(np.asarray(self.pushed_out(a), dtype=np.float64), ends.shape)
        geoms = shapely.linestrings(np.stack((start, ends), axis=1))
        return np.asarray(~shapely.intersects(self.blocked, geoms), dtype=bool)


class VisibilityGraph:
    """Visibility graph of the inflated obstacles inside the walled field, for virtual goals.

    Nodes sit at the convex corners of the obstacles (and walls) inflated by ``clearance_m``
    (a round inflation with a vertex every 45 degrees, simplified), 1 um outside it, so every
    node keeps at least ``clearance_m`` from every obstacle and wall. Corners of one
    obstacle's inflation that fall inside another's are dropped with it. Edges join points that
    see each other (:meth:`FreeSpace.is_visible`: the robot radius kept from everything). The
    static part (nodes, node-node edges, all-pairs shortest paths by Floyd-Warshall) is
    computed once; :meth:`shortest_path` then tests only the segments from its two end points
    to the nodes, and equals Dijkstra on the graph with those two points added.

    Why the path is short: around a convex corner the nodes lie on the circle of radius
    ``clearance_m``, so a path through them is inscribed in the round inflation and no longer
    than the shortest path that keeps ``clearance_m`` everywhere; its chords dip to
    ``clearance_m * cos(22.5 deg)`` near a corner and to the robot radius where a straight
    edge passes an obstacle.

    Args:
        obstacles: The obstacles (polygons). The HVFF policy passes the known ones only; an
            oracle may pass all of them.
        size_m: Field size ``(W, H)`` [m]; the rectangle ``[0, W] x [0, H]`` is walled.
        robot_radius_m: Robot radius [m].
        clearance_m: Node clearance ``d`` [m], at least the robot radius (the paper's
            ``d >= 0.5 dia_robot``); default :data:`VIRTUAL_GOAL_CLEARANCE_DIAMETERS` robot
            diameters.

    Raises:
        ValueError: for a non-positive size or radius, or a clearance below the radius.
    """

    def __init__(self, obstacles: Sequence[Polygon], size_m: tuple[float, float],
                 robot_radius_m: float, clearance_m: float | None = None) -> None:
        self.free_space = FreeSpace(obstacles, size_m, robot_radius_m)
        d = 2.0 * VIRTUAL_GOAL_CLEARANCE_DIAMETERS * robot_radius_m if clearance_m is None \
            else float(clearance_m)
        if not (d >= robot_radius_m and math.isfinite(d)):
            raise ValueError(f"clearance_m must be at least the robot radius "
                             f"{robot_radius_m:g} m (Section 4.1.4.2: d >= 0.5 dia_robot), got "
                             f"{clearance_m!r}")
        self.clearance_m = d
        self.nodes = self._make_nodes(d)
        n = len(self.nodes)
        dist = np.full((n, n), np.inf)
        np.fill_diagonal(dist, 0.0)
        if n > 1:
            i, j = np.triu_indices(n, k=1)
            ok = ~shapely.intersects(self.free_space.blocked, shapely.linestrings(
                np.stack((self.nodes[i], self.nodes[j]), axis=1)))
            lengths = np.hypot(*(self.nodes[i[ok]] - self.nodes[j[ok]]).T)
            dist[i[ok], j[ok]] = lengths
            dist[j[ok], i[ok]] = lengths
        self.num_edges = int(np.isfinite(dist).sum() - n) // 2
        self._dist, self._next = _floyd_warshall(dist)
        self._goal_cache: tuple[Point2, npt.NDArray[np.bool_], npt.NDArray[np.float64]] | None \
            = None

    @classmethod
    def from_known_map(cls, known_map: KnownMap,
                       clearance_m: float | None = None) -> VisibilityGraph:
        """The graph of ``known_map``'s known obstacles (what HVFF may use)."""
        return cls([o.polygon for o in known_map.obstacles], known_map.size_m,
                   known_map.robot_radius_m, clearance_m)

    def _make_nodes(self, d: float) -> npt.NDArray[np.float64]:
        solid = self.free_space.solid
        grown = solid.buffer(d + _EPS_M, quad_segs=_NODE_QUAD_SEGS)
        grown = grown.simplify(0.01 * d, preserve_topology=True)
        w, h = self.free_space.size_m
        points: list[npt.NDArray[np.float64]] = []
        for poly in _polygons(grown):
            poly = orient(poly, 1.0)  # material on the left of every ring
            for ring in (poly.exterior, *poly.interiors):
                c = np.asarray(ring.coords)[:-1]
                e0 = c - np.roll(c, 1, axis=0)
                e1 = np.roll(c, -1, axis=0) - c
                convex = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0] > 0.0
                points.append(c[convex])
        pts = np.concatenate(points) if points else np.zeros((0, 2))
        inside = (pts[:, 0] > 0) & (pts[:, 0] < w) & (pts[:, 1] > 0) & (pts[:, 1] < h)
        pts = pts[inside]
        # Simplification may leave a vertex a hair inside another obstacle's inflation.
        clear = shapely.distance(solid, shapely.points(pts)) >= d
        return np.asarray(pts[clear], dtype=np.float64)

    def is_visible(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """See :meth:`FreeSpace.is_visible`."""
        return self.free_space.is_visible(a, b)

    def clearance(self, p: Sequence[float], include_walls: bool = False) -> float:
        """See :meth:`FreeSpace.clearance`."""
        return self.free_space.clearance(p, include_walls)

    def shortest_path(self, a: Sequence[float], b: Sequence[float]) -> tuple[Point2, ...] | None:
        """The shortest path ``(a, nodes..., b)`` from ``a`` to ``b`` on the graph, or ``None``.

        ``(a, b)`` if ``b`` is visible from ``a``. The segments from ``b`` to the nodes are
        cached, so repeated queries to the same goal test only those from ``a``.
        """
        pa = _check_point("a", a)
        pb = _check_point("b", b)
        if self.free_space.is_visible(pa, pb):
            return (pa, pb)
        if len(self.nodes) == 0:
            return None
        if self._goal_cache is not None and self._goal_cache[0] == pb:
            vis_b, len_b = self._goal_cache[1], self._goal_cache[2]
        else:
            vis_b = self.free_space.visible_from(pb, self.nodes, targets_clear=True)
            len_b = np.hypot(*(self.nodes - np.asarray(pb)).T)
            self._goal_cache = (pb, vis_b, len_b)
        vis_a = self.free_space.visible_from(pa, self.nodes, targets_clear=True)
        ia, ib = np.flatnonzero(vis_a), np.flatnonzero(vis_b)
        if len(ia) == 0 or len(ib) == 0:
            return None
        len_a = np.hypot(*(self.nodes[ia] - np.asarray(pa)).T)
        total = len_a[:, None] + self._dist[np.ix_(ia, ib)] + len_b[ib][None, :]
        k = int(np.argmin(total))
        if not np.isfinite(total.flat[k]):
            return None
        i, j = int(ia[k // len(ib)]), int(ib[k % len(ib)])
        chain = [i]
        while chain[-1] != j:
            chain.append(int(self._next[chain[-1], j]))
        return (pa, *(_xy(self.nodes[c]) for c in chain), pb)


def _floyd_warshall(dist: npt.NDArray[np.float64]
                    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """All-pairs shortest paths and the next hop on each (numpy, O(n^3) vectorised)."""
    n = dist.shape[0]
    d = dist.copy()
    nxt = np.tile(np.arange(n, dtype=np.int64), (n, 1))
    nxt[~np.isfinite(d)] = -1
    for k in range(n):
        alt = d[:, k:k + 1] + d[k:k + 1, :]
        better = alt < d - 1e-12
        if better.any():
            d = np.where(better, alt, d)
            nxt = np.where(better, nxt[:, k:k + 1], nxt)
    return d, nxt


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
