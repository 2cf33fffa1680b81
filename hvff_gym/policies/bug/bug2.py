"""Bug2 (Lumelsky and Stepanov 1987) with the range ring as its contact sensor."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import Info, Information, Planner
from hvff_gym.policies.bug.boundary import follow_heading
from hvff_gym.policies.bug.core import BugPolicy, Point
from hvff_gym.policies.bug.params import Bug2Params
from hvff_gym.policies.bug.sensing import free_travel


class Bug2Policy(BugPolicy):
    """Bug2: along the m-line to the goal, round each obstacle met, leave on the m-line.

    Lumelsky, V. J. and Stepanov, A. A. (1987), "Path-planning strategies for a point
    mobile automaton moving amidst unknown obstacles of arbitrary shape", Algorithmica
    2:403-430, section 3 (algorithm Bug2, its path-length bound ``D + sum_i n_i p_i / 2``
    and its termination test). The m-line is the segment from the start to the goal,
    fixed at :meth:`reset`.

    1. Motion to goal: move along the m-line toward the goal until an obstacle is met:
       the corridor of half-width ``radius + corridor_margin_m`` ahead along the m-line
       has at most ``clearance_m`` of free travel left (head-on, the rim is then
       ``clearance_m + corridor_margin_m``, 0.3 m, from the obstacle). The robot is a
       disc, and touching a wall ends a ``collision="terminate"`` episode, so "contact"
       is sensed with the range ring at that standoff. That position is the hit point H.
    2. Boundary following, with the obstacle on the ``params.side`` (default right: the
       robot turns left at H and goes round clockwise), at ``radius + clearance_m`` from
       the nearest sensed point, until the robot meets the m-line again at a point Q with
       ``d(Q, T) < d(H, T)`` and the way along the m-line toward the goal is free; Q is the
       leave point, and step 1 resumes.
    3. If the robot comes back to H without leaving, the goal is unreachable (section 3's
       test). A policy cannot end the episode, so it records a ``"loop"`` event and
       follows on until the step limit ends the episode.

    Sensor-based: it reads the ranges, ``info["pose"]`` and ``info["goal"]``, and from the
    known map only the robot's size, the drive limits and the sensor geometry.

    Args:
        known_map: The a-priori map (its obstacles are never read).
        params: See :class:`Bug2Params`.

    Attributes:
        params: The parameters.
        mline: The m-line's start and goal ``((sx, sy), (tx, ty))`` [m], None before reset.
        hit_point: The current (or last) hit point H, None before the first hit.
        unreachable: The robot came back to H without leaving (the goal is unreachable).
    """

    name = "bug2"
    information: ClassVar[Information] = "sensors"
    planner: ClassVar[Planner] = "none"

    def __init__(self, known_map: KnownMap, params: Bug2Params | None = None) -> None:
        params = self.checked_params(params, Bug2Params)
        super().__init__(known_map, params)
        self.params = params
        self.mline: tuple[Point, Point] | None = None
        self.hit_point: Point | None = None
        self.unreachable = False
        self._offset_m = 0.0
        self._away = False

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Fix the m-line from the current position to the goal; forget the last episode."""
        super().reset(observation, info, seed=seed)
        assert self.position is not None and self.goal is not None
        self.mline = (self.position, self.goal)
        self.hit_point = None
        self.unreachable = False
        self._offset_m = 0.0
        self._away = False

    def mline_offset_m(self, x: float, y: float) -> float:
        """Signed distance of ``(x, y)`` from the m-line's line [m], positive to its left."""
        assert self.mline is not None
        (sx, sy), (tx, ty) = self.mline
        length = math.hypot(tx - sx, ty - sy)
        return ((tx - sx) * (y - sy) - (ty - sy) * (x - sx)) / length

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """One step of Bug2: the wheel command ``(left, right)`` in ``[-1, 1]``."""
        p = self.params
        x, y, heading = self.sense(observation, info)
        assert self.mline is not None
        (sx, sy), (tx, ty) = self.mline
        near = self.memory.near(x, y, self.max_range_m)
        offsets = near - np.array([x, y])
        d_goal = math.hypot(tx - x, ty - y)
        ux, uy = (tx - sx), (ty - sy)
        length = math.hypot(ux, uy)
        ux, uy = ux / length, uy / length
        offset = self.mline_offset_m(x, y)
        # Rim travel along the m-line toward the goal before a sensed point is in the way.
        corridor = self.radius_m + p.corridor_margin_m
        free = free_travel(offsets, (ux, uy), corridor)
        goal_in_reach = free >= d_goal - self.radius_m

        if self.mode == "boundary-following":
            assert self.hit_point is not None
            d_hit = math.hypot(tx - self.hit_point[0], ty - self.hit_point[1])
            # On the m-line: the segment from start to goal, not the line beyond either end.
            along = (x - sx) * ux + (y - sy) * uy
            crossed = 0.0 <= along <= length and (
                abs(offset) <= p.mline_tolerance_m or (offset > 0.0) != (self._offset_m > 0.0)
            )
            closer = d_goal < d_hit - p.leave_margin_m
            way_free = goal_in_reach or free > p.clearance_m + p.leave_free_m
            if crossed and closer and way_free:
                self.mode = "motion-to-goal"
                self.log(
                    "leave",
                    {"mline_offset_m": offset, "hit_goal_distance_m": d_hit, "free_m": free},
                )
            else:
                hx, hy = self.hit_point
                from_hit = math.hypot(x - hx, y - hy)
                if from_hit > 2.0 * p.loop_distance_m:
                    self._away = True
                elif self._away and from_hit < p.loop_distance_m and not self.unreachable:
                    self.unreachable = True
                    self.log("loop", {"hit_goal_distance_m": d_hit})
        if self.mode == "motion-to-goal" and not goal_in_reach and free <= p.clearance_m:
            self.mode = "boundary-following"
            self.hit_point = (x, y)
            self._away = False
            self.unreachable = False
            self.log("hit", {"mline_offset_m": offset, "free_m": free})
        self._offset_m = offset
        self.steps += 1

        if self.mode == "boundary-following":
            step = follow_heading(x, y, near, p.side, self.standoff_m, p)
            assert step is not None  # a hit needs a sensed point
            return self.drive(heading, step.heading_rad, offsets)
        # On the m-line: steer at a point ahead of the projection, which pulls back onto it.
        along = (x - sx) * ux + (y - sy) * uy
        ahead = min(along + p.mline_lookahead_m, length)
        aim_x, aim_y = sx + ahead * ux, sy + ahead * uy
        if ahead >= length or math.hypot(aim_x - x, aim_y - y) < 1e-6:
            aim_x, aim_y = tx, ty
        desired = math.atan2(aim_y - y, aim_x - x)
        return self.drive(heading, desired, offsets, stop_extra_m=0.5 * p.clearance_m)

    def draw(self, canvas: Any) -> None:
        """The m-line, the hit and leave points, the sensed points and the mode."""
        if self.mline is not None:
            canvas.line(self.mline[0], self.mline[1], (0, 158, 115, 160), width_px=2)
        if self.hit_point is not None:
            colour = (0, 0, 0) if self.unreachable else (213, 94, 0)
            canvas.circle(self.hit_point, self.params.loop_distance_m, colour, width_px=1)
        self.draw_common(canvas)
