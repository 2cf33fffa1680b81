"""Step II of the paper (Section 5): the areas of the known map prone to local minima.

Everything here reads a :class:`~hvff_gym.envs.known_map.KnownMap` (field bounds, *known*
obstacles, robot diameter) and nothing else, so it never sees the unknown obstacles. It is
pure geometry (shapely and numpy).

* :func:`find_pockets` returns the concave pockets of each known obstacle and of each group of
  obstacles closer to each other than the robot's diameter (:func:`obstacle_groups`; Fig. 3b:
  two touching bars make a V). A pocket is the convex hull minus the obstacle; its mouth
  ``p-p'`` is the hull edge that closes it (Section 4.1.2.2, Steps 1-2). The pockets, and
  what makes one a trap, are defined once, in :mod:`hvff_gym.planning.traps`.
* :func:`find_narrow_openings` returns the gaps the robot fits through but VFF may not, which
  ``T_nso`` tests (Section 4.1.4.1; :mod:`~hvff_gym.policies.hvff.line_of_sight`).

Field walls are not part of any pocket: which stretch of a wall would close a pocket is not
well defined (the whole wall turns every obstacle that touches it into a huge pocket), and the
exit of a region closed by a wall is an opening between an obstacle and the wall, which
:func:`find_narrow_openings` does look at. The visibility graph of the VGC
(:mod:`~hvff_gym.policies.hvff.vgc`) does include the walls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning import clusters, traps
from hvff_gym.planning.traps import Pocket
from hvff_gym.planning.visibility import EPS_M, Point2, as_point

NARROW_OPENING_MAX_DIAMETERS = 3.0
"""Default upper bound of a narrow opening's width, in robot diameters. A gap this narrow
leaves the robot's centre at most one diameter from each side, where the repulsion of both
sides is strong enough to stop VFF (Section 4.1.4.1: "the orifice is wide enough [but] the
robot might still find it difficult to maneuver its way unaided")."""


def obstacle_groups(known_map: KnownMap, gap_m: float | None = None) -> list[tuple[int, ...]]:
    """Known obstacles grouped by gaps narrower than ``gap_m`` (default the robot diameter).

    The robot cannot pass between members of a group, so to VFF a group is one obstacle.
    Groups are sorted by their smallest index; indices refer to ``known_map.obstacles``.
    """
    link = known_map.robot_diameter_m if gap_m is None else gap_m
    return clusters.obstacle_groups(known_map.scene().obstacles, link)


def find_pockets(
    known_map: KnownMap, min_depth_m: float | None = None, min_mouth_m: float | None = None
) -> tuple[Pocket, ...]:
    """Step II (Section 5): the concave pockets of the *known* obstacles, automatically:
    :func:`hvff_gym.planning.traps.find_pockets` on ``known_map.scene()`` (the one trap
    definition; see there for ``min_depth_m`` and ``min_mouth_m``).

    Returns:
        The pockets, sorted by their smallest obstacle index, then by mouth.
    """
    return traps.find_pockets(known_map.scene(), min_depth_m, min_mouth_m)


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
    # Only pairs whose boxes come within ``top`` can be openings, and only obstacles whose
    # boxes come within EPS_M of an opening can close it (STR trees, not every pair); the
    # distances and shortest segments are one shapely call over all candidates.
    pairs = clusters.near_pairs(polys, top)
    shapes = np.asarray([*polys, *walls.values()], dtype=object)
    names = [None] * len(polys) + list(walls)
    cand = np.asarray(
        [*pairs, *((i, len(polys) + k) for i in range(len(polys)) for k in range(len(walls)))],
        dtype=np.intp,
    ).reshape(-1, 2)
    gaps = shapely.distance(shapes[cand[:, 0]], shapes[cand[:, 1]])
    fits = (dia < gaps) & (gaps <= top)
    cand, gaps = cand[fits], gaps[fits]
    segs = shapely.shortest_line(shapes[cand[:, 0]], shapes[cand[:, 1]])
    lo, hi = shapely.bounds(segs)[:, :2] - 2.0 * EPS_M, shapely.bounds(segs)[:, 2:] + 2.0 * EPS_M
    seg_of, near = shapely.STRtree(polys).query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
    third = (near != cand[seg_of, 0]) & (near != cand[seg_of, 1])
    seg_of, near = seg_of[third], near[third]
    closed = np.zeros(len(cand), dtype=bool)
    closed[
        seg_of[shapely.distance(np.asarray(polys, dtype=object)[near], segs[seg_of]) < EPS_M]
    ] = True
    out: list[NarrowOpening] = []
    for (i, j), gap, seg, shut in zip(cand.tolist(), gaps.tolist(), segs, closed, strict=True):
        if shut:  # a third obstacle closes it
            continue
        wall = names[j]
        p, q = (as_point(c) for c in seg.coords)
        out.append(
            NarrowOpening(
                segment=(p, q),
                width_m=float(gap),
                obstacle_indices=(i,) if wall else (i, j),
                wall=wall,
            )
        )
    return tuple(out)
