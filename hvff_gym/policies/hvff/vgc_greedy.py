"""The Virtual Goal Concept as the paper builds it (Section 4.1.4.2): a greedy chain
backtracked from the real goal around the obstacle in the way.

:func:`greedy_virtual_goal_chain` follows Steps 1-4 of Section 4.1.4.2 literally:

* Steps 1-2: the real goal ``o'`` and the robot ``o``.
* Step 3: "from the goal position, backtrack along a projected line of sight towards the
  robot position skirting the perimeter of the intervening obstacle". The intervening
  obstacle is the first one the sight line from the goal toward the robot meets ("the
  placement of virtual goal is always adjacent to the obstacle closest to the goal",
  Section 4.1), an obstacle being a group of known obstacles closer to each other than the
  robot's diameter (the robot cannot pass between them: Fig. 3b's touching bars are one).
  Its perimeter is walked on the points ``d`` from its convex vertices
  (:func:`~hvff_gym.planning.visibility.corner_rings`, the points the visibility graph is
  made of), in ring order.
* Step 4, ``(V_rg, d)``: walking on from the latest anchor (the goal, then the latest
  virtual goal), the virtual goal is the last perimeter point still visible from the
  anchor (``V_rg = 1``) before the first one that is not (Section 4.1.3: "if the object's
  visibility is obscured at point p_{i+n} then the preceding point p_{i+n-1} is considered
  for the virtual position"), and every point keeps ``d`` from every known obstacle and
  wall (``d >= 0.5 dia_robot``).
* ``V_mr``: placing stops as soon as the robot sees the latest virtual goal (``V_mr = 0``);
  a walk never goes past the robot: once it reaches points the robot sees, the virtual goal
  is the last of those (still visible from the anchor) and it is the last one placed.

Where the paper leaves room, this module decides:

* **Which side.** At each new intervening obstacle both directions are walked to their
  first virtual goal; the one with the shorter detour ``|anchor - vg| + |vg - robot|`` is
  taken first (a tie keeps the current direction; at the first obstacle, counter-clockwise),
  and if the walk that way fails, the other way from the same anchor. The tries nest: a
  failure further on falls back to an earlier obstacle's other side (depth first).
* **How far along the perimeter.** As far as the points stay visible from the anchor and
  clear by ``d``: the first point that is hidden, or lies closer than ``d`` to something,
  ends the stretch.
* **Another obstacle in the way.** After each virtual goal the sight line to the robot is
  tested again; if another obstacle now intercepts it first, that one is skirted next (its
  side chosen as above), unless the anchor sees none of its perimeter points either way
  (it sees that obstacle face on, through a gap): then the current obstacle is skirted on
  until the next one comes into view. From the goal itself, with no obstacle to skirt on,
  the virtual goal goes on the sight line where it comes within ``d`` of that face (Step 4:
  "along the line of sight"; ``d`` "between VG and the edge of the obstacle"). If the walk
  cannot move on because the next perimeter point is hidden by, or lies within ``d`` of,
  another obstacle, it switches to that obstacle with the same hand (its perimeter in the
  same rotational sense), so a cluster of obstacles is skirted on its outside.
* **Failure.** A side fails when the next perimeter point is closed off by a field wall or
  by the obstacle itself (nothing to switch to), when a point would be placed twice, or
  after :data:`MAX_VIRTUAL_GOALS` virtual goals; the whole search fails after
  :data:`MAX_STRETCHES` perimeter stretches. With every side failed there is no chain
  (``None``) and the policy drives plain VFF to the goal, as the paper's Step IV would.

The chain is local and greedy, not optimal: it may be longer than the shortest path on the
visibility graph (:func:`~hvff_gym.policies.hvff.vgc.virtual_goal_chain`, which ``hvff``
uses with ``HVFFExtensions.shortest_chain``), and it can fail where that one does not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from hvff_gym.planning import clusters
from hvff_gym.planning.scene import Scene
from hvff_gym.planning.visibility import (
    EPS_M,
    VIRTUAL_GOAL_CLEARANCE_DIAMETERS,
    FreeSpace,
    Point2,
    check_point,
    corner_rings,
    polygons_in,
)
from hvff_gym.policies.hvff.vgc import VirtualGoalChain

MAX_VIRTUAL_GOALS = 24
"""The failure bound on a chain's length: a side that has placed this many virtual goals
without the robot seeing the last one has failed. Ours: a walk places one at each turn of
the perimeter that hides the next stretch; the Table 2 chains need at most ten."""

MAX_STRETCHES = 120
"""The failure bound on the work: perimeter stretches walked over every side tried (each
a few sight-line tests, about 1 ms), after which the chain fails."""

CCW, CW = 1, -1
"""Walking directions along a perimeter: counter-clockwise (the obstacle on the left,
looking from the goal toward the robot) and clockwise."""


@dataclass(frozen=True)
class Perimeter:
    """The perimeter of one obstacle (a group of known obstacles), as Step 3 walks it.

    Attributes:
        members: Indices of the group's polygons in :attr:`ObstaclePerimeters.polygons`.
        ring: The group's outline grown by ``d``, counter-clockwise.
        points: The convex corners of :attr:`ring` ``(K, 2)`` [m], in ring order: each lies
            ``d`` from a convex vertex of the group.
        at_m: Where each point lies along :attr:`ring` from its start [m].
        valid: Whether each point keeps ``d`` from every known obstacle and wall and lies in
            the field (a virtual goal may only go there).
    """

    members: tuple[int, ...]
    ring: LinearRing
    points: npt.NDArray[np.float64]
    at_m: npt.NDArray[np.float64]
    valid: npt.NDArray[np.bool_]

    @property
    def length_m(self) -> float:
        """Length of :attr:`ring` [m]."""
        return float(self.ring.length)


class ObstaclePerimeters:
    """The known obstacles' perimeters and free space, built once per map.

    Args:
        obstacles: The known obstacles (polygons); touching ones are merged.
        size_m: Field size ``(W, H)`` [m], walled.
        robot_radius_m: Robot radius [m]: sight lines keep it
            (:class:`~hvff_gym.planning.visibility.FreeSpace`), and obstacles closer than
            twice it form one group.
        clearance_m: ``d`` [m], at least the radius (``d >= 0.5 dia_robot``); default
            :data:`~hvff_gym.planning.visibility.VIRTUAL_GOAL_CLEARANCE_DIAMETERS` robot
            diameters, as the visibility graph's.

    Raises:
        ValueError: for a clearance below the radius (and as :class:`FreeSpace`).
    """

    def __init__(
        self,
        obstacles: Sequence[Polygon],
        size_m: tuple[float, float],
        robot_radius_m: float,
        clearance_m: float | None = None,
    ) -> None:
        self.free_space = FreeSpace(obstacles, size_m, robot_radius_m)
        r = self.free_space.robot_radius_m
        d = 2.0 * VIRTUAL_GOAL_CLEARANCE_DIAMETERS * r if clearance_m is None else clearance_m
        if not (math.isfinite(d) and d >= r):
            raise ValueError(
                f"clearance_m must be at least the robot radius {r:g} m (Section 4.1.4.2: "
                f"d >= 0.5 dia_robot), got {clearance_m!r}"
            )
        self.clearance_m = float(d)
        self.polygons = polygons_in(self.free_space.obstacles)
        w, h = self.free_space.size_m
        solid = self.free_space.solid
        perimeters: list[Perimeter] = []
        blockers: list[BaseGeometry] = []
        for members in clusters.obstacle_groups(self.polygons, 2.0 * r):
            group = unary_union([self.polygons[i] for i in members])
            for cr in corner_rings(group, d):
                if not cr.exterior or len(cr.corners) == 0:
                    continue  # a hole of the group: walled in, nothing to skirt
                pts = np.asarray(cr.corners, dtype=np.float64)
                inside = (pts[:, 0] > 0) & (pts[:, 0] < w) & (pts[:, 1] > 0) & (pts[:, 1] < h)
                clear = shapely.distance(solid, shapely.points(pts)) >= d
                at = shapely.line_locate_point(cr.ring, shapely.points(pts))
                perimeters.append(
                    Perimeter(
                        members=members,
                        ring=cr.ring,
                        points=pts,
                        at_m=np.asarray(at, dtype=np.float64),
                        valid=np.asarray(inside & clear, dtype=bool),
                    )
                )
                # What blocks a sight line: the group grown by the radius, as FreeSpace's.
                blockers.append(group.buffer(r - EPS_M, quad_segs=16))
        self.perimeters: tuple[Perimeter, ...] = tuple(perimeters)
        self._blockers = np.array(blockers, dtype=object)
        shapely.prepare(self._blockers)

    @classmethod
    def from_scene(cls, scene: Scene, clearance_m: float | None = None) -> ObstaclePerimeters:
        """The perimeters of ``scene``'s obstacles (HVFF passes ``known_map.scene()``)."""
        return cls(scene.obstacles, scene.size_m, scene.robot_radius_m, clearance_m)

    # ------------------------------------------------------------------ geometry

    def visible(self, a: Point2, targets: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        """Which rows of ``targets`` (perimeter points, clear by ``d``) ``a`` sees."""
        return self.free_space.visible_from(a, targets, targets_clear=True)

    def first_blocker(self, a: Point2, b: Point2) -> int | None:
        """Index into :attr:`perimeters` of the obstacle the segment ``a-b`` meets first
        from ``a`` (grown by the robot radius), or None if no obstacle blocks it."""
        pa, pb = self.free_space.pushed_out(a), self.free_space.pushed_out(b)
        if pa == pb:
            return None
        hits = shapely.intersection(self._blockers, LineString([pa, pb]))
        hit = ~shapely.is_empty(hits)
        if not hit.any():
            return None
        gaps = np.where(hit, shapely.distance(Point(pa), hits), np.inf)
        return int(np.argmin(gaps))

    def nearest_other(self, k: int, p: Point2) -> int | None:
        """The obstacle other than ``k`` within ``d`` of ``p`` (the nearest), or None: what
        makes a perimeter point of ``k`` invalid, unless it is a wall."""
        gaps = shapely.distance(self._blockers, Point(p))
        gaps[k] = np.inf
        j = int(np.argmin(gaps))
        r = self.free_space.robot_radius_m
        return j if gaps[j] + r < self.clearance_m else None


def greedy_virtual_goal_chain(
    perimeters: ObstaclePerimeters,
    robot: Sequence[float],
    goal: Sequence[float],
    max_goals: int = MAX_VIRTUAL_GOALS,
) -> VirtualGoalChain | None:
    """The virtual goals of Section 4.1.4.2 placed as the paper places them, or None.

    Backtracking from ``goal`` (Steps 1-3), around the obstacle in the way, each virtual goal
    the last perimeter point visible from the one before (``V_rg``) at clearance ``d``
    (Step 4), until the robot sees the last one placed (``V_mr = 0``). See the module
    docstring for the side, the stretch, the next obstacle and the failure bounds.

    Returns:
        The chain (robot to goal order; empty if the robot sees the goal), or None if every
        side tried fails.
    """
    o = check_point("robot", robot)
    g = check_point("goal", goal)
    d = perimeters.clearance_m
    if perimeters.free_space.is_visible(o, g):  # V_mr = 0 for the real goal: none needed
        return VirtualGoalChain(robot=o, goal=g, virtual_goals=(), clearance_m=d)
    first = perimeters.first_blocker(g, o)
    if first is None:
        return None  # only a wall is in the way (ends pressed against it): nothing to skirt
    walk = _Walk(perimeters, o, max_goals)
    start = _entry(perimeters.perimeters[first], g, o)
    placed = walk.arrive(g, first, start, CCW, [])
    if placed is None:
        return None
    return VirtualGoalChain(robot=o, goal=g, virtual_goals=tuple(reversed(placed)), clearance_m=d)


def _entry(per: Perimeter, a: Point2, b: Point2) -> float:
    """Where the walk around ``per`` starts for the sight line ``a-b``: where that line first
    crosses the grown outline [m along the ring], or the outline point nearest ``a`` if
    ``a`` is inside it."""
    if Polygon(per.ring).contains(Point(a)):
        return float(per.ring.project(Point(a)))
    cut = shapely.get_coordinates(LineString([a, b]).intersection(per.ring))
    if len(cut) == 0:
        return float(per.ring.project(Point(a)))
    first = cut[int(np.argmin(np.hypot(*(cut - np.asarray(a)).T)))]
    return float(per.ring.project(Point(first)))


def _order(per: Perimeter, at_m: float, side: int, skip: int | None) -> npt.NDArray[np.intp]:
    """The perimeter's point indices in walking order from ``at_m`` in direction ``side``,
    one lap, without ``skip`` (the anchor itself)."""
    ahead = np.mod(side * (per.at_m - at_m), per.length_m)
    if skip is not None:
        ahead[skip] = np.inf
    order = np.argsort(ahead, kind="stable")
    return order[np.isfinite(ahead[order])]


class _Walk:
    """One chain's search: the module docstring's rules, depth first over the sides."""

    def __init__(self, perimeters: ObstaclePerimeters, robot: Point2, max_goals: int) -> None:
        self.p = perimeters
        self.robot = robot
        self.max_goals = max_goals
        self.budget = MAX_STRETCHES  # perimeter stretches walked, over every side tried

    def stretch(
        self, k: int, anchor: Point2, at_m: float, side: int, skip: int | None
    ) -> tuple[int | None, bool, int | None]:
        """Step 4 along perimeter ``k`` from ``at_m``: the virtual goal's point index (None if
        the very next point is hidden or not clear), whether the robot sees it (the chain
        ends there), and the index of the first point that ended the stretch (None if the
        whole lap is clear and visible)."""
        per = self.p.perimeters[k]
        order = _order(per, at_m, side, skip)
        if len(order) == 0:
            return None, False, None
        pts = per.points[order]
        ok = per.valid[order].copy()
        if ok.any():
            ok[ok] = self.p.visible(anchor, pts[ok])  # V_rg
        stop = int(np.argmin(ok)) if not ok.all() else len(order)
        blocked_at = int(order[stop]) if stop < len(order) else None
        if stop == 0:
            return None, False, blocked_at
        seen = self.p.visible(self.robot, pts[:stop])  # V_mr along the stretch
        if seen.any():
            first = int(np.argmax(seen))
            rest = seen[first:]
            last = first + (int(np.argmin(rest)) - 1 if not rest.all() else len(rest) - 1)
            return int(order[last]), True, blocked_at
        return int(order[stop - 1]), False, blocked_at

    def choose_side(self, k: int, anchor: Point2, at_m: float, prefer: int) -> tuple[int, bool]:
        """The direction whose first virtual goal on ``k`` makes the shorter detour
        ``|anchor - vg| + |vg - robot|`` (``prefer`` on a tie or if neither moves), and
        whether either direction moves at all."""
        cost = {}
        for s in (prefer, -prefer):
            j, _, _ = self.stretch(k, anchor, at_m, s, None)
            if j is not None:
                q = self.p.perimeters[k].points[j]
                cost[s] = math.dist(anchor, q) + math.dist(q, self.robot)
        if not cost:
            return prefer, False
        return min(cost, key=lambda s: (cost[s], s != prefer)), True

    def arrive(
        self, anchor: Point2, k: int, at_m: float, prefer: int, placed: list[Point2]
    ) -> list[Point2] | None:
        """Skirt obstacle ``k``, which the sight line from ``anchor`` meets at ``at_m``: the
        side of the shorter detour first, then the other; the virtual goals so far plus
        those placed from here, in placing order, or None if both sides fail."""
        side, moves = self.choose_side(k, anchor, at_m, prefer)
        if not moves:
            # The anchor sees the obstacle in the way face on (through a gap) but no point
            # of its perimeter either way: Step 4 "along the line of sight", the virtual
            # goal where that line comes within d of the obstacle's edge.
            e = self._on_sight_line(k, anchor, at_m)
            if e is None or e in placed:
                return None
            placed = [*placed, e]
            if self.p.free_space.is_visible(self.robot, e):  # V_mr = 0
                return placed
            anchor = e
            side, moves = self.choose_side(k, anchor, at_m, side)
            if not moves:
                return None
        for s in (side, -side):
            out = self.follow(anchor, k, at_m, s, None, placed)
            if out is not None:
                return out
        return None

    def follow(
        self,
        anchor: Point2,
        k: int,
        at_m: float,
        side: int,
        on: int | None,
        placed: list[Point2],
    ) -> list[Point2] | None:
        """Walk perimeter ``k`` going ``side`` from ``anchor`` (its point ``on``, or the ring
        position ``at_m``), placing virtual goals, on to the next obstacle in the way; the
        virtual goals in placing order, or None if this side fails."""
        while len(placed) < self.max_goals:
            self.budget -= 1
            if self.budget < 0:
                return None
            j, ends, blocked_at = self.stretch(k, anchor, at_m, side, on)
            if j is None:
                # The next point is hidden or too close to something: skirt what closes it,
                # with the same hand, if that is another obstacle.
                switched = None if blocked_at is None else self._switch(k, anchor, blocked_at)
                if switched is None:
                    return None
                k, at_m = switched
                j, ends, _ = self.stretch(k, anchor, at_m, side, None)
                if j is None:
                    return None
            per = self.p.perimeters[k]
            q = (float(per.points[j, 0]), float(per.points[j, 1]))
            if q in placed:
                return None
            placed = [*placed, q]
            if ends or self.p.free_space.is_visible(self.robot, q):  # V_mr = 0
                return placed
            anchor, on, at_m = q, j, float(per.at_m[j])
            nxt = self.p.first_blocker(anchor, self.robot)
            if nxt is None:
                return None  # only a wall hides the robot: nothing to skirt
            if nxt != k:  # another obstacle intercepts the sight line: skirt it next ...
                start = _entry(self.p.perimeters[nxt], anchor, self.robot)
                if self.choose_side(nxt, anchor, start, side)[1]:
                    return self.arrive(anchor, nxt, start, side, placed)
                # ... unless the anchor sees none of its perimeter (only a face, through a
                # gap): then skirt this one on, until the next one comes into view.
        return None

    def _on_sight_line(self, k: int, anchor: Point2, at_m: float) -> Point2 | None:
        """The point of perimeter ``k``'s grown outline at ``at_m`` (where the sight line
        from ``anchor`` crosses it), if it keeps ``d`` from everything and ``anchor`` sees
        it; else None."""
        c = self.p.perimeters[k].ring.interpolate(at_m)
        e = (float(c.x), float(c.y))
        w, h = self.p.free_space.size_m
        if not (0.0 < e[0] < w and 0.0 < e[1] < h):
            return None
        if self.p.free_space.clearance(e, include_walls=True) < self.p.clearance_m:
            return None
        if not self.p.free_space.is_visible(anchor, e):
            return None
        return e

    def _switch(self, k: int, anchor: Point2, blocked: int) -> tuple[int, float] | None:
        """The obstacle that closes perimeter ``k`` at point ``blocked`` (hides it from the
        anchor, or lies within ``d`` of it) and where its walk starts; None if that is the
        obstacle itself or a wall."""
        per = self.p.perimeters[k]
        b = (float(per.points[blocked, 0]), float(per.points[blocked, 1]))
        if per.valid[blocked]:
            other = self.p.first_blocker(anchor, b)
            if other is None or other == k:
                return None
            return other, _entry(self.p.perimeters[other], anchor, b)
        other = self.p.nearest_other(k, b)
        if other is None:
            return None
        return other, float(self.p.perimeters[other].ring.project(Point(b)))
