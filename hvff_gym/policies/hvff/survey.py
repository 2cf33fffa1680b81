"""Step II of the paper (Section 5): the areas of the known map prone to local minima.

Everything here reads a :class:`~hvff_gym.envs.known_map.KnownMap` (field bounds, *known*
obstacles, robot diameter) and nothing else, so it never sees the unknown obstacles. It is
pure geometry (shapely and numpy).

* :func:`find_pockets` returns the concave pockets of each known obstacle and of each group of
  obstacles closer to each other than the robot's diameter (:func:`obstacle_groups`; Fig. 3b:
  two touching bars make a V). A pocket is the convex hull minus the obstacle; its mouth
  ``p-p'`` is the hull edge that closes it (Section 4.1.2.2, Steps 1-2).
* :func:`find_narrow_openings` returns the gaps the robot fits through but VFF may not, which
  ``T_nso`` tests (Section 4.1.4.1; :mod:`~hvff_gym.policies.hvff.line_of_sight`).

Field walls are not part of any pocket: which stretch of a wall would close a pocket is not
well defined (the whole wall turns every obstacle that touches it into a huge pocket), and the
exit of a region closed by a wall is an opening between an obstacle and the wall, which
:func:`find_narrow_openings` does look at. The visibility graph of the VGC
(:mod:`~hvff_gym.policies.hvff.vgc`) does include the walls.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning import clusters
from hvff_gym.planning.visibility import EPS_M, Point2, as_point, lines_in, polygons_in

NARROW_OPENING_MAX_DIAMETERS = 3.0
"""Default upper bound of a narrow opening's width, in robot diameters. A gap this narrow
leaves the robot's centre at most one diameter from each side, where the repulsion of both
sides is strong enough to stop VFF (Section 4.1.4.1: "the orifice is wide enough [but] the
robot might still find it difficult to maneuver its way unaided")."""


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
    return clusters.obstacle_groups(known_map.scene().obstacles, link)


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
    known_map: KnownMap, min_depth_m: float | None = None, min_mouth_m: float | None = None
) -> tuple[Pocket, ...]:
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
                if not any(
                    pocket.polygon.symmetric_difference(g.polygon).area < 1e-6 * pocket.polygon.area
                    for g in group_pockets
                ):
                    found.append(pocket)
    return tuple(sorted(found, key=lambda k: (min(k.obstacle_indices), k.mouth)))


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


def find_narrow_openings(
    known_map: KnownMap, max_width_m: float | None = None
) -> tuple[NarrowOpening, ...]:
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
    walls = {
        "left": LineString([(0, 0), (0, h)]),
        "right": LineString([(w, 0), (w, h)]),
        "bottom": LineString([(0, 0), (w, 0)]),
        "top": LineString([(0, h), (w, h)]),
    }
    candidates: list[tuple[BaseGeometry, BaseGeometry, tuple[int, ...], str | None]] = [
        (polys[i], polys[j], (i, j), None) for i, j in itertools.combinations(range(len(polys)), 2)
    ]
    candidates += [
        (polys[i], line, (i,), name) for i in range(len(polys)) for name, line in walls.items()
    ]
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
        out.append(
            NarrowOpening(segment=(p, q), width_m=float(gap), obstacle_indices=indices, wall=wall)
        )
    return tuple(out)
