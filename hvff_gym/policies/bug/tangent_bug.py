"""TangentBug (Kamon, Rivlin and Rimon 1998) with the range-sensor ring."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.bug.boundary import follow_heading
from hvff_gym.policies.bug.core import BugPolicy, Point
from hvff_gym.policies.bug.params import Side, TangentBugParams
from hvff_gym.policies.bug.sensing import (
    blocking_point,
    connected,
    free_ranges,
    ring_directions,
    ring_free_ranges,
)


@dataclass(frozen=True)
class TangentView:
    """The local tangent graph of one step.

    Attributes:
        ranges_m: Free range of each ring direction in the grown C-space [m].
        nodes: The tangent-graph nodes ``(K, 2)`` [m]: the goal when the way to it is
            free within range, else the edge nodes of the range discontinuities.
        node_headings_rad: For each node, the direction to move in toward it [rad]: to the
            goal, or along the free direction just past the edge.
        node_sides: For each node, the side of the direction of travel its obstacle edge
            lies on (``"left"`` or ``"right"``; ``"left"`` for the goal).
        best: Index of the node moved toward, -1 if there is none: the one minimising
            ``d(x, O) + d(O, T)``, or the last step's node while that is within
            ``node_hysteresis_m`` of the minimum.
        heuristic_m: The minimum of ``d(x, O) + d(O, T)`` over the nodes, the heuristic
            distance [m] (``inf`` without nodes).
        direct: The way to the goal is free within the sensing range.
    """

    ranges_m: np.ndarray
    nodes: np.ndarray
    node_headings_rad: tuple[float, ...]
    node_sides: tuple[Side, ...]
    best: int
    heuristic_m: float
    direct: bool


class TangentBugPolicy(BugPolicy):
    """TangentBug: motion to goal through the local tangent graph, then boundary following.

    Kamon, I., Rivlin, E. and Rimon, E. (1998), "TangentBug: A range-sensor-based navigation
    algorithm", The International Journal of Robotics Research 17(9):934-953, section 2
    (the local tangent graph, the motion-to-goal and boundary-following behaviours and
    their transition conditions, with ``d_followed`` and ``d_reach``); the presentation
    follows Choset et al., *Principles of Robot Motion* (2005), section 2.3.

    - The local tangent graph is built in the C-space of obstacles grown by the robot's
      radius plus ``grow_margin_m``: a ring of ``ring_directions`` free ranges among the
      sensed points within the sensing range (the current ray ends and the remembered
      ones, :class:`~hvff_gym.policies.bug.sensing.PointMemory`), capped at the sensor's
      max range. Its nodes are the goal, when the way to it is free within range, or else
      the edge nodes of the range discontinuities: where two neighbouring free ranges
      differ by more than ``discontinuity_m``, the node lies on the farther direction at
      the nearer range (at least ``node_min_m``), just past the obstacle's grown edge;
      where the boundary leaves the sensing range is such a node too. Only nodes at
      least ``node_progress_m`` nearer the goal than the robot count (Choset et al.):
      without one, the robot is at a local minimum, the heuristic distance infinite.
    - Motion to goal: move toward the node O minimising the heuristic distance
      ``d(x, O) + d(O, T)``, until that distance rises more than ``heuristic_rise_m``
      above its minimum over this motion-to-goal segment (the robot is at a local minimum
      of d(., T)). The minimum restarts when the way to the goal becomes blocked: a newly
      seen obstacle raises the heuristic once; only a rise while the robot moves on counts.
    - Boundary following, in the direction of the last motion to goal (the side of the
      chosen node's obstacle edge), at ``radius + clearance_m``. ``d_followed`` is the
      least distance to the goal of the followed obstacle's grown boundary seen since
      boundary following began (the followed obstacle is the C-space obstacle, points
      linked by gaps narrower than the grown robot, that blocked the way to the goal at
      the switch, tracked from step to step; its boundary is its points' distance less
      the grown radius); ``d_reach`` the least distance to the goal of the visible free
      space (the segments of the ring). It ends when ``d_reach < d_followed -
      leave_margin_m``. A loop back to where it began (the goal is unreachable) is
      recorded as a ``"loop"`` event; the robot follows on until the step limit.

    Sensor-based: it reads the ranges, ``info["pose"]`` and ``info["goal"]``, and from the
    known map only the robot's size, the drive limits and the sensor geometry (max range).

    Args:
        known_map: The a-priori map (its obstacles are never read).
        params: See :class:`TangentBugParams`.

    Attributes:
        params: The parameters.
        view: The last step's local tangent graph (None before the first step).
        follow_side: The side the followed obstacle is kept on.
        d_followed_m: ``d_followed`` of the current boundary following [m].
        d_reach_m: The last ``d_reach`` [m].
        unreachable: Boundary following came back to where it began.
    """

    name = "tangent-bug"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "local"

    def __init__(self, known_map: KnownMap, params: TangentBugParams | None = None) -> None:
        params = self.checked_params(params, TangentBugParams)
        super().__init__(known_map, params)
        self.params = params
        self.grown_m = self.radius_m + params.grow_margin_m
        self._dirs = ring_directions(params.ring_directions)
        self.view: TangentView | None = None
        self.follow_side: Side = "left"
        self.d_followed_m = math.inf
        self.d_reach_m = math.inf
        self.unreachable = False
        self._h_min = math.inf
        self._last_direct = True
        self._last_side: Side = "left"
        self._follow_start: Point = (0.0, 0.0)
        self._anchor: Point = (0.0, 0.0)
        self._away = False

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Forget the previous episode."""
        super().reset(observation, info, seed=seed)
        self.view = None
        self.follow_side = "left"
        self.d_followed_m = math.inf
        self.d_reach_m = math.inf
        self.unreachable = False
        self._h_min = math.inf
        self._last_direct = True
        self._last_side = "left"
        self._away = False

    # ------------------------------------------------------------------ the tangent graph

    def tangent_view(
        self, x: float, y: float, offsets: np.ndarray, target: Point | None = None
    ) -> TangentView:
        """The local tangent graph at ``(x, y)`` among sensed points ``offsets`` (relative).

        Args:
            x: Robot x [m].
            y: Robot y [m].
            offsets: Sensed points relative to the robot ``(M, 2)`` [m].
            target: The edge node chosen in the last step, if any: it is kept while within
                ``node_hysteresis_m`` of the best heuristic.
        """
        assert self.goal is not None
        p = self.params
        tx, ty = self.goal
        cap = self.max_range_m
        raw = ring_free_ranges(offsets, self._dirs.shape[0], self.grown_m, cap)
        # Each direction takes the least of itself and its two neighbours: a one-direction
        # gap (as between two discs the next scan will join) is no passage, and every edge
        # moves a direction inward, to the safe side.
        ranges = np.minimum(raw, np.minimum(np.roll(raw, 1), np.roll(raw, -1)))
        d_goal = math.hypot(tx - x, ty - y)
        if d_goal < 1e-9:
            return TangentView(ranges, np.array([[tx, ty]]), (0.0,), ("left",), 0, 0.0, True)
        u = np.array([[(tx - x) / d_goal, (ty - y) / d_goal]])
        free_goal = float(free_ranges(offsets, u, self.grown_m, cap)[0])
        if free_goal >= min(d_goal, cap) - 1e-9:
            heading = math.atan2(ty - y, tx - x)
            return TangentView(ranges, np.array([[tx, ty]]), (heading,), ("left",), 0, d_goal, True)
        # Range discontinuities: ring k and k+1 (counter-clockwise) differ by a jump; the node
        # lies on the farther direction at the nearer range.
        nxt = np.roll(ranges, -1)
        # Where the obstacle boundary leaves the sensing range is an edge node too, however
        # gently the range grows toward it.
        horizon = cap - 1e-9
        jump_ccw = (nxt - ranges > p.discontinuity_m) | ((nxt >= horizon) & (ranges < horizon))
        jump_cw = (ranges - nxt > p.discontinuity_m) | ((ranges >= horizon) & (nxt < horizon))
        # jump_ccw: the far side is k+1, the edge on the right of it; jump_cw: the far side
        # is k, the edge on its left.
        k = np.arange(ranges.shape[0])
        nodes: list[np.ndarray] = []
        headings: list[float] = []
        sides: list[Side] = []
        n = ranges.shape[0]
        for near, far, side in [(int(i), (int(i) + 1) % n, "right") for i in k[jump_ccw]] + [
            ((int(i) + 1) % n, int(i), "left") for i in k[jump_cw]
        ]:
            # A robot that came within the margin of the edge it rounds (the range toward it
            # 0) would see the node under itself: it lies at least node_min_m out.
            reach = min(max(float(ranges[near]), p.node_min_m), float(ranges[far]))
            node = np.array([x, y]) + reach * self._dirs[far]
            # Only nodes nearer the goal than the robot (Choset et al. 2005, section 2.3):
            # an edge the robot stands at, or one that leads away, is no way round.
            if math.hypot(tx - node[0], ty - node[1]) >= d_goal - p.node_progress_m:
                continue
            nodes.append(node)
            # The robot heads along the free direction past the edge, which is defined even
            # when it is at the edge itself (the node then under it).
            headings.append(float(math.atan2(self._dirs[far, 1], self._dirs[far, 0])))
            sides.append(side)
        if not nodes:
            return TangentView(ranges, np.zeros((0, 2)), (), (), -1, math.inf, False)
        arr = np.array(nodes)
        h = np.hypot(arr[:, 0] - x, arr[:, 1] - y) + np.hypot(arr[:, 0] - tx, arr[:, 1] - ty)
        best = int(np.argmin(h))
        h_min = float(h[best])
        if target is not None:
            # Keep heading for the node chosen last step (the one nearest to it now) unless
            # another is better by node_hysteresis_m: two nodes of about the same heuristic
            # on either side would otherwise take turns, and the robot would spin between.
            gap = np.hypot(arr[:, 0] - target[0], arr[:, 1] - target[1])
            same = int(np.argmin(gap))
            if gap[same] <= p.node_track_m and h[same] <= h_min + p.node_hysteresis_m:
                best = same
        return TangentView(ranges, arr, tuple(headings), tuple(sides), best, h_min, False)

    def _followed(self, x: float, y: float, near: np.ndarray) -> np.ndarray:
        """The followed obstacle's sensed points among ``near`` ``(K, 2)`` [m].

        The obstacle is the C-space one (points linked by gaps the robot cannot pass,
        twice the grown radius) holding the point nearest to the anchor, which moves to
        the obstacle's point nearest the robot every step.
        """
        off = near - np.array(self._anchor)
        seed = int(np.argmin(np.einsum("ij,ij->i", off, off)))
        cluster = near[connected(near, seed, 2.0 * self.grown_m)]
        rel = cluster - np.array([x, y])
        nearest = cluster[int(np.argmin(np.einsum("ij,ij->i", rel, rel)))]
        self._anchor = (float(nearest[0]), float(nearest[1]))
        return cluster

    def _followed_distance_m(self, cluster: np.ndarray) -> float:
        """Least goal distance of the followed obstacle's grown boundary in view [m]."""
        assert self.goal is not None
        d = np.hypot(cluster[:, 0] - self.goal[0], cluster[:, 1] - self.goal[1])
        return max(float(d.min()) - self.grown_m, 0.0)

    def _reach_m(self, x: float, y: float, ranges: np.ndarray) -> float:
        """``d_reach``: least goal distance over the visible free segments [m]."""
        assert self.goal is not None
        tx, ty = self.goal
        gx, gy = tx - x, ty - y
        along = np.clip(self._dirs @ np.array([gx, gy]), 0.0, ranges)
        px = along * self._dirs[:, 0] - gx
        py = along * self._dirs[:, 1] - gy
        return float(np.min(np.hypot(px, py)))

    # ------------------------------------------------------------------ Policy API

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """One step of TangentBug: the wheel command ``(left, right)`` in ``[-1, 1]``."""
        p = self.params
        x, y, heading = self.sense(observation, info)
        near = self.memory.near(x, y, self.max_range_m + self.grown_m)
        offsets = near - np.array([x, y])
        target = None
        last = self.view
        if (
            self.mode == "motion-to-goal"
            and last is not None
            and not last.direct
            and last.best >= 0
        ):
            target = (float(last.nodes[last.best, 0]), float(last.nodes[last.best, 1]))
        view = self.tangent_view(x, y, offsets, target)
        self.view = view

        if self.mode == "boundary-following":
            # d_reach is 0 only when the goal itself is in view: a way "free within range"
            # reaches no nearer than the range allows (leaving on it re-entered the trap).
            assert self.goal is not None
            d_goal = math.hypot(self.goal[0] - x, self.goal[1] - y)
            in_view = view.direct and d_goal <= self.max_range_m
            self.d_reach_m = 0.0 if in_view else self._reach_m(x, y, view.ranges_m)
            if self.d_reach_m < self.d_followed_m - p.leave_margin_m:
                self.mode = "motion-to-goal"
                self.log("leave", {"d_reach_m": self.d_reach_m, "d_followed_m": self.d_followed_m})
                self._h_min = view.heuristic_m
            else:
                cluster = self._followed(x, y, near)
                self.d_followed_m = min(self.d_followed_m, self._followed_distance_m(cluster))
                fx, fy = self._follow_start
                from_start = math.hypot(x - fx, y - fy)
                if from_start > 2.0 * p.loop_distance_m:
                    self._away = True
                elif self._away and from_start < p.loop_distance_m and not self.unreachable:
                    self.unreachable = True
                    self.log("loop", {"d_followed_m": self.d_followed_m})
        elif view.direct:
            # Motion straight to the goal: the heuristic is d(x, T).
            self._h_min = (
                min(self._h_min, view.heuristic_m) if self._last_direct else view.heuristic_m
            )
        else:
            if self._last_direct:
                # The way to the goal just became blocked: the jump is new information.
                self._h_min = view.heuristic_m
            if view.best < 0 or view.heuristic_m > self._h_min + p.heuristic_rise_m:
                self.mode = "boundary-following"
                self.follow_side = self._last_side if view.best < 0 else view.node_sides[view.best]
                self.log("hit", {"heuristic_m": view.heuristic_m, "heuristic_min_m": self._h_min})
                # The obstacle to follow is the one blocking the way to the goal.
                assert self.goal is not None
                d_goal = math.hypot(self.goal[0] - x, self.goal[1] - y)
                u = ((self.goal[0] - x) / d_goal, (self.goal[1] - y) / d_goal)
                i = blocking_point(offsets, u, self.grown_m, self.max_range_m)
                self._anchor = (float(near[i, 0]), float(near[i, 1])) if i >= 0 else (x, y)
                self.d_followed_m = self._followed_distance_m(self._followed(x, y, near))
                self._follow_start = (x, y)
                self._away = False
                self.unreachable = False
            else:
                self._h_min = min(self._h_min, view.heuristic_m)
        if self.mode == "motion-to-goal":
            self._last_direct = view.direct
            if view.best >= 0 and not view.direct:
                self._last_side = view.node_sides[view.best]
        else:
            self._last_direct = False
        self.steps += 1

        if self.mode == "motion-to-goal" and view.best >= 0:
            return self.drive(heading, view.node_headings_rad[view.best], offsets)
        # Boundary following (or a leave toward free space that has no node yet: the
        # follower carries the robot on until the next step finds one).
        followed = self._followed(x, y, near) if near.shape[0] else near
        step = follow_heading(x, y, followed, self.follow_side, self.standoff_m, p)
        assert step is not None  # with no sensed point the way to the goal is free
        return self.drive(heading, step.heading_rad, offsets)

    def draw(self, canvas: Any) -> None:
        """The tangent nodes (the chosen one larger), the line to it, the grown free ring."""
        view = self.view
        if view is not None and self.position is not None:
            x, y = self.position
            ring = np.array([x, y]) + view.ranges_m[:, None] * self._dirs
            canvas.polyline(ring, (86, 180, 233, 160), width_px=1, closed=True)
            for k, node in enumerate(view.nodes):
                size = 7 if k == view.best else 4
                canvas.marker((float(node[0]), float(node[1])), (204, 121, 167), size, "o")
            if view.best >= 0:
                bx, by = view.nodes[view.best]
                canvas.line((x, y), (float(bx), float(by)), (204, 121, 167), width_px=2)
        self.draw_common(canvas)
