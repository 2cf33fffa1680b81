"""Moving obstacles: where each is, and where it goes next (no pymunk here).

:class:`MovingObstacles` holds the state of a workspace's moving obstacles (each a convex
polygon that translates, :class:`~hvff_gym.workspace.Motion`) and plans one control step at a
time; :class:`~hvff_gym.sim.world.World` turns the plan into kinematic pymunk bodies.

Why planned, not simulated: a pymunk kinematic body goes through everything, static shapes
included. So every step is checked before it is taken: the region the polygon sweeps (the
convex hull of its two poses, exact for a convex polygon) must stay inside the field and
clear of every static obstacle (the shapely union the world keeps), else the motion's own
rule applies (a velocity reflects, a random walk draws a new heading, a waypoint step that
would cut a corner stops at the corner), and a step that still does not fit is not taken. A
moving obstacle therefore never overlaps a wall or a static obstacle, not even by a
contact's depth. The robot is checked next, at its
pose before the step: a swept region within ``margin_m`` of the robot's rim triggers
``on_block`` (unless the obstacle is already that near and the step takes it farther);
``"push"`` moves anyway unless the robot, shoved by the step, would no longer be free
(``robot_free``), which keeps the robot from being crushed against a wall.

The robot meets a moving obstacle as pymunk resolves a kinematic body: with no force limit
of its own. ``"wait"`` and ``"reverse"`` never drive an obstacle into the robot (only the
robot can drive into one, as into a wall); ``"push"`` shoves it at the obstacle's speed,
bounded by the crush test above, not by a force.

Time counts in control steps (an int), the only randomness is a random walk's generator
(seeded at :meth:`MovingObstacles.reset`), so a step is a pure function of the state, the
robot's pose and the seed: the same seed and actions give bitwise the same motion.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point

from hvff_gym.workspace import MovingObstacle, Workspace

TRAIL_STEPS = 20
"""Positions kept per moving obstacle for the rendered trail (2 s at 0.1 s steps)."""
RANDOM_WALK_TAG = 0x6D6F76
"""Mixed into a random walk's seed, so that its draws are no other generator's."""
REDRAWS = 8
"""Headings a random walk tries when its next step would meet a wall or static obstacle."""


class MovingObstacles:
    """The moving obstacles of one world: state, plan of a step, edges for the sensor.

    Args:
        workspace: Its ``moving_obstacles`` are simulated (the static ones are the
            ``solid`` passed to :meth:`plan`).
        control_dt_s: Length of a control step [s].
        margin_m: How near the robot's rim a swept region may come before ``on_block``
            applies [m]: the robot's own travel in one step, so that a waiting obstacle is
            never run into by its own motion.
    """

    def __init__(self, workspace: Workspace, control_dt_s: float, margin_m: float) -> None:
        self.obstacles: tuple[MovingObstacle, ...] = workspace.moving_obstacles
        self.size_m = workspace.size_m
        self.radius_m = workspace.robot_radius_m
        self.dt_s = float(control_dt_s)
        self.margin_m = float(margin_m)
        self.vertices = [np.asarray(o.vertices, dtype=np.float64) for o in self.obstacles]
        self._vertex_boxes = [
            (float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()), float(v[:, 1].max()))
            for v in self.vertices
        ]  # each polygon's bounding box at offset 0
        self.centroids = [
            (float(o.polygon.centroid.x), float(o.polygon.centroid.y)) for o in self.obstacles
        ]
        rows = [
            (*v[k], *(v[(k + 1) % len(v)] - v[k])) for v in self.vertices for k in range(len(v))
        ]
        edges = np.asarray(rows, dtype=np.float64).reshape(-1, 4)
        self._p0 = np.ascontiguousarray(edges[:, 0:2])
        self.edge_e = np.ascontiguousarray(edges[:, 2:4])
        """Edge vectors of every moving polygon, ``(K, 2)`` [m]: fixed, since they translate."""
        self._owner = np.repeat(np.arange(len(self.vertices)), [len(v) for v in self.vertices])
        self.edge_p = self._p0.copy()
        """Edge start points at the current poses, ``(K, 2)`` [m]."""
        self.reset(0)

    def __len__(self) -> int:
        return len(self.obstacles)

    def reset(self, seed: int) -> None:
        """Every obstacle back at its start pose; random walks seeded from ``seed``."""
        n = len(self.obstacles)
        self.steps = 0
        self.offsets: list[tuple[float, float]] = [(0.0, 0.0)] * n
        self.legs = [1] * n
        self.directions = [1] * n
        self.velocities = [o.motion.velocity_mps for o in self.obstacles]
        self.rngs = [np.random.default_rng([seed, RANDOM_WALK_TAG, i]) for i in range(n)]
        self.headings = [0.0] * n
        self.turn_in = [0] * n  # control steps until the next heading draw
        self._next_legs: list[tuple[int, int]] = list(zip(self.legs, self.directions, strict=True))
        self.trails: list[deque[tuple[float, float]]] = [
            deque([c], maxlen=TRAIL_STEPS) for c in self.centroids
        ]
        self._update_edges()
        self._boxes_of: Any = None  # the solid whose part boxes _boxes holds
        self._boxes: list[tuple[float, float, float, float]] = []

    def centre_xy(self, i: int) -> tuple[float, float]:
        """Obstacle ``i``'s centroid now [m]."""
        (cx, cy), (dx, dy) = self.centroids[i], self.offsets[i]
        return (cx + dx, cy + dy)

    def poses(self) -> tuple[tuple[float, float], ...]:
        """Each obstacle's centroid ``(x [m], y [m])`` now (they translate, never turn)."""
        return tuple(self.centre_xy(i) for i in range(len(self.obstacles)))

    def polygons(self) -> list[np.ndarray]:
        """Each obstacle's vertices now, ``(n_i, 2)`` [m]."""
        return [v + np.asarray(d) for v, d in zip(self.vertices, self.offsets, strict=True)]

    def _update_edges(self) -> None:
        if len(self._owner):
            self.edge_p = self._p0 + np.asarray(self.offsets)[self._owner]

    # ------------------------------------------------------------------ one step

    def plan(
        self,
        solid: Any,
        robot_xy: tuple[float, float],
        robot_free: Callable[[float, float], bool],
    ) -> list[tuple[float, float]]:
        """Decide this control step's move of every obstacle; the new offsets [m].

        Nothing moves until :meth:`commit`; the world sets each body's velocity to
        ``(new - old) / dt`` for the substeps and then commits.

        Args:
            solid: The static obstacles' union (shapely, prepared or not).
            robot_xy: The robot's centre before the step [m].
            robot_free: Whether the robot would fit at a point (walls and static obstacles).
        """
        out: list[tuple[float, float]] = []
        elapsed_s = self.steps * self.dt_s
        self._next_legs = list(zip(self.legs, self.directions, strict=True))
        for i, o in enumerate(self.obstacles):
            a = self.offsets[i]
            if elapsed_s < o.motion.start_delay_s:
                out.append(a)
                continue
            b = self._propose(i, a, solid)
            if b != a:
                b = self._robot_rule(i, a, b, solid, robot_xy, robot_free)
            if b == a:  # not moving: a waypoint path stays on its leg (or its reversed one)
                self._next_legs[i] = (self.legs[i], self.directions[i])
            out.append(b)
        return out

    def commit(self, offsets: list[tuple[float, float]]) -> None:
        """Take the step :meth:`plan` decided."""
        self.steps += 1
        self.offsets = list(offsets)
        self.legs = [leg for leg, _ in self._next_legs]
        self.directions = [d for _, d in self._next_legs]
        for i in range(len(self.obstacles)):
            self.trails[i].append(self.centre_xy(i))
        self._update_edges()

    def _fits(self, i: int, a: tuple[float, float], b: tuple[float, float], solid: Any) -> bool:
        """Whether obstacle ``i`` may sweep from offset ``a`` to ``b``: inside the field and
        clear of the static obstacles.

        The swept region is the convex hull of the polygon at ``a`` and at ``b``; its bounds
        are those of the two polygons' vertices (the hull's vertices are among them), so the
        field test and a first test against the static parts' bounding boxes need no
        shapely geometry. Only a swept box that overlaps a static part's box (edges touching
        included) builds the hull and asks shapely, so the answer is the same as always
        asking it.
        """
        # min_k(v_k + a) is min_k(v_k) + a in floating point too (rounding is monotonic).
        vx0, vy0, vx1, vy1 = self._vertex_boxes[i]
        x0, x1 = min(vx0 + a[0], vx0 + b[0]), max(vx1 + a[0], vx1 + b[0])
        y0, y1 = min(vy0 + a[1], vy0 + b[1]), max(vy1 + a[1], vy1 + b[1])
        w, h = self.size_m
        if x0 < 0.0 or y0 < 0.0 or x1 > w or y1 > h:
            return False
        if not any(
            bx0 <= x1 and bx1 >= x0 and by0 <= y1 and by1 >= y0
            for bx0, by0, bx1, by1 in self._part_boxes(solid)
        ):
            return True
        return not bool(shapely.intersects(solid, self._swept(i, a, b)))

    def _part_boxes(self, solid: Any) -> list[tuple[float, float, float, float]]:
        """The bounding boxes ``(x0, y0, x1, y1)`` of ``solid``'s parts (cached per
        ``solid``)."""
        if self._boxes_of is not solid:
            bounds = np.asarray(shapely.bounds(shapely.get_parts(solid)), dtype=np.float64)
            self._boxes = [
                (float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in bounds.reshape(-1, 4)
            ]
            self._boxes_of = solid
        return self._boxes

    def _swept(self, i: int, a: tuple[float, float], b: tuple[float, float]) -> Any:
        v = self.vertices[i]
        pts = np.concatenate((v + np.asarray(a), v + np.asarray(b)))
        return shapely.convex_hull(shapely.multipoints(pts))

    def _propose(self, i: int, a: tuple[float, float], solid: Any) -> tuple[float, float]:
        motion = self.obstacles[i].motion
        dt = self.dt_s
        if motion.type == "waypoints":
            b, leg, direction = self._along_path(i, motion.speed_mps * dt)
            if not self._fits(i, a, b, solid):
                # A step round a corner cuts it (validation checks the legs, not the chord):
                # go to the corner this step, along the validated leg.
                b, leg, direction = self._along_path(i, motion.speed_mps * dt, to_corner=True)
                if not self._fits(i, a, b, solid):
                    return a
            self._next_legs[i] = (leg, direction)
            return b
        if motion.type == "velocity":
            vx, vy = self.velocities[i]
            for cx, cy in ((vx, vy), (-vx, vy), (vx, -vy), (-vx, -vy)):
                b = (a[0] + cx * dt, a[1] + cy * dt)
                if self._fits(i, a, b, solid):
                    self.velocities[i] = (cx, cy)
                    return b
            return a
        rng = self.rngs[i]
        if self.turn_in[i] <= 0:
            self.headings[i] = float(rng.uniform(0.0, 2.0 * math.pi))
            self.turn_in[i] = max(1, round(motion.turn_every_s / dt))
        self.turn_in[i] -= 1
        step_m = motion.speed_mps * dt
        for _ in range(REDRAWS + 1):
            heading = self.headings[i]
            b = (a[0] + step_m * math.cos(heading), a[1] + step_m * math.sin(heading))
            if self._fits(i, a, b, solid):
                return b
            self.headings[i] = float(rng.uniform(0.0, 2.0 * math.pi))
        return a

    def _along_path(
        self, i: int, distance_m: float, to_corner: bool = False
    ) -> tuple[tuple[float, float], int, int]:
        """The offset ``distance_m`` further along obstacle ``i``'s waypoints (no farther
        than the next waypoint if ``to_corner``), and the waypoint it then heads to and its
        direction of travel."""
        motion = self.obstacles[i].motion
        wps = motion.waypoints
        n = len(wps)
        w0 = wps[0]
        a = self.offsets[i]
        x, y = w0[0] + a[0], w0[1] + a[1]
        leg, direction = self.legs[i], self.directions[i]
        remaining = distance_m
        for _ in range(4 * n + 4):  # a step longer than the whole path: stop at a corner
            tx, ty = wps[leg]
            d = math.hypot(tx - x, ty - y)
            if d > remaining:
                x += (tx - x) * (remaining / d)
                y += (ty - y) * (remaining / d)
                break
            x, y = tx, ty
            remaining -= d
            leg, direction = self._next_leg(leg, direction, n, motion.mode)
            if to_corner:
                break
        return (x - w0[0], y - w0[1]), leg, direction

    @staticmethod
    def _next_leg(leg: int, direction: int, n: int, mode: str) -> tuple[int, int]:
        if mode == "loop":
            return (leg + direction) % n, direction
        if not 0 <= leg + direction < n:
            direction = -direction
        return leg + direction, direction

    def _robot_rule(
        self,
        i: int,
        a: tuple[float, float],
        b: tuple[float, float],
        solid: Any,
        robot_xy: tuple[float, float],
        robot_free: Callable[[float, float], bool],
    ) -> tuple[float, float]:
        """``b``, or what ``on_block`` makes of it when the step would meet the robot."""
        near_m = self.radius_m + self.margin_m
        vx0, vy0, vx1, vy1 = self._vertex_boxes[i]
        x, y = robot_xy
        # The swept region's bounding box first: most steps are nowhere near the robot.
        if (
            x + near_m < vx0 + min(a[0], b[0])
            or x - near_m > vx1 + max(a[0], b[0])
            or y + near_m < vy0 + min(a[1], b[1])
            or y - near_m > vy1 + max(a[1], b[1])
        ):
            return b
        robot = Point(robot_xy)
        if self._swept(i, a, b).distance(robot) >= near_m:
            return b
        before_m = self._swept(i, a, a).distance(robot)
        if before_m < near_m and self._swept(i, b, b).distance(robot) > before_m:
            return b  # already near and moving away: free to go
        motion = self.obstacles[i].motion
        if motion.on_block == "push":
            shoved = (robot_xy[0] + b[0] - a[0], robot_xy[1] + b[1] - a[1])
            return b if robot_free(*shoved) else a
        if motion.on_block == "reverse":
            if motion.type == "waypoints":
                # Head back to the waypoint it came from (the advance _propose found is dropped).
                n = len(motion.waypoints)
                leg, direction = self.legs[i], self.directions[i]
                self.legs[i], self.directions[i] = (leg - direction) % n, -direction
            elif motion.type == "velocity":
                vx, vy = self.velocities[i]
                self.velocities[i] = (-vx, -vy)
            else:
                self.headings[i] = math.remainder(self.headings[i] + math.pi, 2.0 * math.pi)
        return a
