"""Free space and the visibility graph of inflated polygonal obstacles in a walled field.

Used by HVFF's Virtual Goal Concept (``hvff_gym.policies.hvff.vgc``) on the known obstacles,
and available to planners that know more. Pure shapely and numpy; built from a
:class:`~hvff_gym.planning.scene.Scene` or from polygons.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points, unary_union

from hvff_gym.planning.graph_search import dense_shortest_chain, shortest_chain
from hvff_gym.planning.scene import Point2, Scene
from hvff_gym.planning.segment_index import SegmentIndex

VIRTUAL_GOAL_CLEARANCE_DIAMETERS = 1.0
"""Default clearance ``d`` of a graph node (a virtual goal) from every obstacle and wall, in
robot diameters. The paper asks ``d >= 0.5 dia_robot`` (Section 4.1.4.2), the least at which
the robot fits; at exactly that the robot touches the obstacle when it stands on the virtual
goal, and VFF's repulsion pushes it off before it gets there. One diameter leaves half a
diameter between the robot's edge and the obstacle."""

EPS_M = 1e-6
"""Geometric tolerance [m]: far below any robot, far above float noise at 1 km."""
DENSE_NODES = 1500
"""Graphs of up to this many nodes test every node pair at their first query, in one
vectorised call, and search the dense matrix; larger ones test edges as the search needs
them (:func:`~hvff_gym.planning.graph_search.shortest_chain`). The chains are the same."""
_MATRIX_NODES = 4096  # up to this many nodes the tested pairs are kept in an n x n byte matrix
_NODE_QUAD_SEGS = 2  # arc vertices every 45 deg around an inflated obstacle's corners
_BLOCK_QUAD_SEGS = 16  # radius inflation: within 0.2 % of the radius of a true disc


def as_point(p: Sequence[float]) -> Point2:
    """``p`` as a tuple of two floats."""
    return (float(p[0]), float(p[1]))


def polygons_in(geom: BaseGeometry) -> list[Polygon]:
    """The non-empty polygons of ``geom`` (itself, or the members of a collection)."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def lines_in(geom: BaseGeometry) -> list[LineString]:
    """The line strings of ``geom``, collections flattened."""
    if geom.is_empty:
        return []
    if isinstance(geom, LineString):
        return [geom]
    out: list[LineString] = []
    for g in getattr(geom, "geoms", []):
        out.extend(lines_in(g))
    return out


def check_point(label: str, p: Sequence[float]) -> Point2:
    """``p`` as a finite point ``(x, y)`` [m].

    Raises:
        ValueError: naming ``label`` if ``p`` is not two finite numbers.
    """
    try:
        x, y = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"{label} must be a point (x, y) in metres, got {p!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)) or len(p) != 2:
        raise ValueError(f"{label} must be a finite point (x, y) in metres, got {p!r}")
    return (x, y)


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

    def __init__(
        self, obstacles: Sequence[Polygon], size_m: tuple[float, float], robot_radius_m: float
    ) -> None:
        w, h = float(size_m[0]), float(size_m[1])
        if not (w > 0.0 and h > 0.0 and math.isfinite(w) and math.isfinite(h)):
            raise ValueError(f"size_m must be two finite numbers > 0, got {size_m!r}")
        if not (robot_radius_m > 0.0 and math.isfinite(robot_radius_m)):
            raise ValueError(f"robot_radius_m must be a finite number > 0, got {robot_radius_m!r}")
        self.size_m = (w, h)
        self.robot_radius_m = float(robot_radius_m)
        self.obstacles: BaseGeometry = unary_union(list(obstacles))
        pad = max(w, h)  # the frame reaches far beyond any inflation we take of it
        self.walls: BaseGeometry = box(-pad, -pad, w + pad, h + pad).difference(box(0.0, 0.0, w, h))
        self.solid: BaseGeometry = unary_union([self.obstacles, self.walls])
        self.blocked: BaseGeometry = self.solid.buffer(
            self.robot_radius_m - EPS_M, quad_segs=_BLOCK_QUAD_SEGS
        )
        shapely.prepare(self.solid)
        shapely.prepare(self.blocked)

    @classmethod
    def from_scene(cls, scene: Scene) -> FreeSpace:
        """The free space of ``scene`` (``known_map.scene()``: the known obstacles)."""
        return cls(scene.obstacles, scene.size_m, scene.robot_radius_m)

    def is_visible(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Whether the segment ``a-b`` keeps the robot radius from every obstacle and wall.

        An end point closer than the radius to an obstacle or wall (a robot pressed against
        it) does not make every segment from it invisible: it is first pushed straight out,
        away from the nearest obstacle point, to the radius (+ 1 um).
        """
        pa = check_point("a", a)
        pb = check_point("b", b)
        return bool(self.visible_from(pa, np.array([pb], dtype=np.float64))[0])

    def clearance(self, p: Sequence[float], include_walls: bool = False) -> float:
        """Distance from ``p`` to the nearest obstacle [m] (0 inside one, ``inf`` if there is
        none); with ``include_walls`` also to the field walls."""
        q = Point(check_point("p", p))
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
        out = self.robot_radius_m + EPS_M
        return (near.x + out * ux, near.y + out * uy)

    def visible_from(
        self, a: Point2, targets: npt.NDArray[np.float64], targets_clear: bool = False
    ) -> npt.NDArray[np.bool_]:
        """Visibility of each row of ``targets`` ``(N, 2)`` from ``a``, vectorised.

        ``targets_clear=True`` promises that every target keeps the robot radius (graph
        nodes do), which skips their clearance test.
        """
        if len(targets) == 0:
            return np.zeros(0, dtype=bool)
        ends = np.array(targets, dtype=np.float64)
        if not targets_clear:
            ends = np.array([self.pushed_out(as_point(e)) for e in ends], dtype=np.float64)
        return self.clear_from(self.pushed_out(a), ends)

    def clear_from(self, start: Point2, ends: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        """Whether each segment from ``start`` to a row of ``ends`` ``(N, 2)`` keeps the
        robot radius from everything, the end points taken as they are (no push out)."""
        if len(ends) == 0:
            return np.zeros(0, dtype=bool)
        begin = np.broadcast_to(np.asarray(start, dtype=np.float64), ends.shape)
        geoms = shapely.linestrings(np.stack((begin, ends), axis=1))
        return np.asarray(~shapely.intersects(self.blocked, geoms), dtype=bool)


class VisibilityGraph:
    """Visibility graph of the inflated obstacles inside the walled field, for virtual goals.

    Nodes sit at the convex corners of the obstacles (and walls) inflated by ``clearance_m``
    (a round inflation with a vertex every 45 degrees, simplified), 1 um outside it, so every
    node keeps at least ``clearance_m`` from every obstacle and wall. Corners of one
    obstacle's inflation that fall inside another's are dropped with it. Edges join points that
    see each other (:meth:`FreeSpace.is_visible`: the robot radius kept from everything). The
    nodes are computed at construction, the edges at the first query: all at once on a
    graph of up to :data:`DENSE_NODES` nodes (by :class:`~hvff_gym.planning.segment_index.
    SegmentIndex`, a grid of the blocked region's boundary), else only as the search needs
    them (:mod:`hvff_gym.planning.graph_search`: an A* bound, then the single-source
    Dijkstra on the nodes that could lie on a shortest way); each pair is tested once per
    graph. Either way the chain is that of the single-source Dijkstra over every edge, ties
    broken as the all-pairs Floyd-Warshall before it broke them.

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

    def __init__(
        self,
        obstacles: Sequence[Polygon],
        size_m: tuple[float, float],
        robot_radius_m: float,
        clearance_m: float | None = None,
    ) -> None:
        self.free_space = FreeSpace(obstacles, size_m, robot_radius_m)
        d = (
            2.0 * VIRTUAL_GOAL_CLEARANCE_DIAMETERS * robot_radius_m
            if clearance_m is None
            else float(clearance_m)
        )
        if not (d >= robot_radius_m and math.isfinite(d)):
            raise ValueError(
                f"clearance_m must be at least the robot radius "
                f"{robot_radius_m:g} m (Section 4.1.4.2: d >= 0.5 dia_robot), got "
                f"{clearance_m!r}"
            )
        self.clearance_m = d
        self.nodes = self._make_nodes(d)
        # Edges are tested when a query needs them (graph_search), each pair once.
        self._pairs: dict[int, bool] = {}
        self._pairs_matrix: npt.NDArray[np.int8] | None = None
        self._dense: npt.NDArray[np.float64] | None = None
        self._segment_index: SegmentIndex | None = None
        self._goal_cache: tuple[Point2, Point2, dict[int, bool]] | None = None
        self._num_edges: int | None = None

    @classmethod
    def from_scene(cls, scene: Scene, clearance_m: float | None = None) -> VisibilityGraph:
        """The graph of ``scene``'s obstacles (HVFF passes ``known_map.scene()``)."""
        return cls(scene.obstacles, scene.size_m, scene.robot_radius_m, clearance_m)

    def _make_nodes(self, d: float) -> npt.NDArray[np.float64]:
        solid = self.free_space.solid
        rings = corner_rings(solid, d)
        pts = np.concatenate([r.corners for r in rings]) if rings else np.zeros((0, 2))
        w, h = self.free_space.size_m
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

        ``(a, b)`` if ``b`` is visible from ``a``. The edges are tested as the search needs
        them (:func:`~hvff_gym.planning.graph_search.shortest_chain`) and remembered, those
        from ``b`` while the goal stays the same, so repeated queries test fewer.
        """
        pa = check_point("a", a)
        pb = check_point("b", b)
        if self.free_space.is_visible(pa, pb):
            return (pa, pb)
        if len(self.nodes) == 0:
            return None
        if self._goal_cache is None or self._goal_cache[0] != pb:
            self._goal_cache = (pb, self.free_space.pushed_out(pb), {})
        _, goal_out, from_goal = self._goal_cache
        start_out = self.free_space.pushed_out(pa)
        from_start: dict[int, bool] = {}

        def a_visible(vs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
            return self._end_visible(start_out, from_start, vs)

        def b_visible(vs: npt.NDArray[np.intp]) -> npt.NDArray[np.bool_]:
            return self._end_visible(goal_out, from_goal, vs)

        n = len(self.nodes)
        if n <= DENSE_NODES:
            # Small graphs: every edge at once (one vectorised test beats many small ones).
            if self._dense is None:
                self._dense = self.edge_lengths()
            everyone = np.arange(n)
            ia = np.flatnonzero(a_visible(everyone))
            ib = np.flatnonzero(b_visible(everyone))
            if len(ia) == 0 or len(ib) == 0:
                return None
            len_a = np.hypot(*(self.nodes[ia] - np.asarray(pa)).T)
            len_b = np.hypot(*(self.nodes - np.asarray(pb)).T)
            chain = dense_shortest_chain(self._dense, ia, len_a, ib, len_b[ib])
        else:
            chain = shortest_chain(self.nodes, pa, pb, self.pairs_visible, a_visible, b_visible)
        if chain is None:
            return None
        return (pa, *(as_point(self.nodes[c]) for c in chain), pb)

    def pairs_visible(
        self, us: npt.NDArray[np.intp], vs: npt.NDArray[np.intp]
    ) -> npt.NDArray[np.bool_]:
        """Whether nodes ``us[k]`` and ``vs[k]`` see each other (an edge), for each ``k``;
        each pair is tested once (the segment from the lower-numbered node) and remembered."""
        lo, hi = np.minimum(us, vs), np.maximum(us, vs)
        n = len(self.nodes)
        if self._pairs_matrix is None and n <= _MATRIX_NODES:
            self._pairs_matrix = np.zeros((n, n), dtype=np.int8)  # 0 untested, 1 seen, 2 hidden
        if self._pairs_matrix is not None:
            state = self._pairs_matrix[lo, hi]
            todo = state == 0
            if todo.any():
                fresh = self._test_pairs(lo[todo], hi[todo])
                state[todo] = np.where(fresh, 1, 2)
                self._pairs_matrix[lo[todo], hi[todo]] = state[todo]
            return np.asarray(state == 1)
        keys = (lo * n + hi).tolist()
        known = self._pairs
        out = np.array([known.get(k, False) for k in keys], dtype=bool)
        miss = np.array([k not in known for k in keys], dtype=bool)
        if miss.any():
            fresh = self._test_pairs(lo[miss], hi[miss])
            out[miss] = fresh
            known.update(zip(np.asarray(keys)[miss].tolist(), fresh.tolist(), strict=True))
        return out

    def _test_pairs(
        self, i: npt.NDArray[np.intp], j: npt.NDArray[np.intp]
    ) -> npt.NDArray[np.bool_]:
        """Whether the segments ``nodes[i]-nodes[j]`` keep the robot radius from everything:
        ``~shapely.intersects(blocked, segment)``, by a grid of ``blocked``'s boundary (the
        nodes lie outside ``blocked`` and inside the field)."""
        return ~self._index().meets(self.nodes[i], self.nodes[j])

    def _index(self) -> SegmentIndex:
        if self._segment_index is None:
            self._segment_index = SegmentIndex(self.free_space.blocked, self.free_space.size_m)
        return self._segment_index

    def _inside_free(self, p: Point2) -> bool:
        """Whether ``p`` lies strictly inside the field and outside ``blocked``."""
        w, h = self.free_space.size_m
        inside = 0.0 < p[0] < w and 0.0 < p[1] < h
        return inside and not self.free_space.blocked.intersects(Point(p))

    def _end_visible(
        self, end: Point2, known: dict[int, bool], vs: npt.NDArray[np.intp]
    ) -> npt.NDArray[np.bool_]:
        """Whether the (pushed out) end point ``end`` sees nodes ``vs``, remembered in ``known``."""
        out = np.array([known.get(v, False) for v in vs.tolist()], dtype=bool)
        todo = np.array([v not in known for v in vs.tolist()], dtype=bool)
        if todo.any():
            ends = self.nodes[vs[todo]]
            if self._inside_free(end):  # both ends outside blocked: the grid's test holds
                begin = np.broadcast_to(np.asarray(end, dtype=np.float64), ends.shape)
                fresh = ~self._index().meets(begin, ends)
            else:
                fresh = self.free_space.clear_from(end, ends)
            out[todo] = fresh
            known.update(zip(vs[todo].tolist(), fresh.tolist(), strict=True))
        return out

    def edge_lengths(self) -> npt.NDArray[np.float64]:
        """Every edge's length as an ``(n, n)`` matrix (``inf``: no edge, 0 on the
        diagonal), every pair tested: ``n^2`` segment tests, for inspection and tests (a
        query needs only a few of them)."""
        n = len(self.nodes)
        dist = np.full((n, n), np.inf)
        np.fill_diagonal(dist, 0.0)
        if n > 1:
            i, j = np.triu_indices(n, k=1)
            ok = self.pairs_visible(i, j)
            lengths = np.hypot(*(self.nodes[i[ok]] - self.nodes[j[ok]]).T)
            dist[i[ok], j[ok]] = lengths
            dist[j[ok], i[ok]] = lengths
        return dist

    @property
    def num_edges(self) -> int:
        """The number of edges (all pairs tested the first time: see :meth:`edge_lengths`)."""
        if self._num_edges is None:
            n = len(self.nodes)
            self._num_edges = int(np.isfinite(self.edge_lengths()).sum() - n) // 2
        return self._num_edges


@dataclass(frozen=True)
class CornerRing:
    """One ring of an outline grown by a clearance, with its convex corners.

    Attributes:
        ring: The ring, oriented with the material on its left (an exterior runs
            counter-clockwise, a hole clockwise).
        corners: Its convex corners ``(K, 2)`` [m], in the ring's order.
        exterior: Whether it is the exterior of its polygon (else a hole).
    """

    ring: LinearRing
    corners: npt.NDArray[np.float64]
    exterior: bool


def corner_rings(geom: BaseGeometry, d: float) -> list[CornerRing]:
    """The rings of ``geom`` grown by ``d`` (+ 1 um) and their convex corners.

    The growth is round with a vertex every 45 degrees, then simplified to 1 % of ``d``, so
    every corner lies ``d`` from a convex vertex of ``geom`` (on the arc around it) and none
    sits at a reflex one. These corners are :class:`VisibilityGraph`'s candidate nodes
    (before it drops those outside the field or within ``d`` of anything) and the perimeter
    points the greedy virtual-goal chain walks (:mod:`hvff_gym.policies.hvff.vgc_greedy`).
    """
    grown = geom.buffer(d + EPS_M, quad_segs=_NODE_QUAD_SEGS)
    grown = grown.simplify(0.01 * d, preserve_topology=True)
    out: list[CornerRing] = []
    for poly in polygons_in(grown):
        poly = orient(poly, 1.0)  # material on the left of every ring
        for k, ring in enumerate((poly.exterior, *poly.interiors)):
            c = np.asarray(ring.coords)[:-1]
            e0 = c - np.roll(c, 1, axis=0)
            e1 = np.roll(c, -1, axis=0) - c
            convex = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0] > 0.0
            out.append(CornerRing(ring=ring, corners=c[convex], exterior=k == 0))
    return out
