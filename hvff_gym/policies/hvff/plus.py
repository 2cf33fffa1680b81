"""HVFF+ (``"hvff+"``): ``hvff`` that also maps what it senses, beyond the paper.

:class:`HVFFPlusPolicy` is :class:`~hvff_gym.policies.hvff.extended.HVFFPolicy` (the survey
of Step II and Step III along the way) whose every re-plan first redoes Step II on the
a-priori map *plus the obstacles sensed so far* (certainty-grid cells above a threshold,
Section 3.1.1, as polygons): the survey, the visibility graphs and the grid path then see a
trap that the map did not show. Between re-plans it keeps Step II's survey on the sensed map
up to date (:class:`~hvff_gym.policies.hvff.sensed.SensedSurvey`) and re-plans as soon as
the sensed obstacles trap VFF's descent toward its target, not only after a stall; and it
turns a robot that VFF's laws hold still in front of a corner (blocked ahead, resultant in
front) on the spot. It moves on from a virtual goal only with the next target in sight on
the sensed map, and places a virtual obstacle only where it leaves VFF's descent toward the
first virtual goal open. Only sensor data is added: the unknown obstacles are never read
from a map. Its effect is reported separately from the paper's HVFF.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.policies.base import COUNTER_KEYS, Info
from hvff_gym.policies.hvff.extended import HVFFExtensions, HVFFPolicy
from hvff_gym.policies.hvff.policy import HVFFParams, HVFFPlan
from hvff_gym.policies.hvff.sensed import SENSED_MARGIN_M, SensedSurvey
from hvff_gym.policies.hvff.step3 import safe_virtual_obstacle
from hvff_gym.policies.vff import Vector
from hvff_gym.workspace import Obstacle


@dataclass(frozen=True)
class StallParams:
    """What :class:`HVFFPlusPolicy` adds to ``hvff`` (beyond the paper): the sensed map at a
    re-plan, the sensed map's check between re-plans, the blocked-ahead turn, the sensed
    sight to the next target, the virtual obstacle's descent check.

    Attributes:
        sensed_certainty: Grid cells at or above this certainty become obstacles on the
            re-planning map. Ours, 6: hit at least twice, so one noisy reading is not a wall.
        sensed_check_every: Every this many steps, if cells have reached
            ``sensed_certainty`` since the last check, the survey is asked on the sensed
            map whether VFF's descent toward the current target now rests away from it
            (:class:`~hvff_gym.policies.hvff.sensed.SensedSurvey`); if it does, re-plan at
            once instead of waiting for a stall. Ours, 5 (0.5 s at the default 0.1 s
            step): under a robot diameter of travel at full speed; 0 switches it off.
        sensed_margin_m: Clearance beyond the robot radius kept from each sensed cell's
            centre in that check [m]; see
            :data:`~hvff_gym.policies.hvff.sensed.SENSED_MARGIN_M`.
        max_sensed_replans: Re-plans of the sensed check per episode at most, a budget of
            its own: they do not use up ``HVFFExtensions.max_replans`` (stalls and targets),
            since each answers new sensor data (measured: on the hidden SPSet04 they took 8
            of the 12 and the stalls after them found none left). Ours, 30.
        blocked_turn_rad_s: When something sensed stands in the corridor ahead within
            VFF's stop distance while the resultant points less than 90 deg off the heading,
            VFF's speed law stops the robot and its turn law holds the heading: a deadlock
            (a robot wedged by a corner in a gap it nearly fits). Once that has lasted
            ``blocked_after_s``, the robot turns on the spot at this rate [rad/s] away from
            the side of the nearest such point, until the corridor is free; the circular
            robot can always turn. Ours, 1.0: half the drive's 2 rad/s, 6 deg a step; 0
            switches it off.
        blocked_after_s: See ``blocked_turn_rad_s`` [s]. Ours, 1.0: the drive needs 0.5 s
            to stop from full speed, so the robot is at rest, and VFF's own law has had the
            chance to turn it free (measured: turning at once, while the robot still rolls
            on, brushed the corner it was passing).
        sighted_reach: A virtual goal within ``HVFFParams.virtual_goal_reached_m`` counts as
            reached only if the next target (the next virtual goal, or the real goal) is in
            sight on the sensed map from where the robot is
            (:meth:`~hvff_gym.policies.hvff.sensed.SensedSurvey.in_sight`), or once the
            robot is within its own radius of it. Ours: the 0.5 m reach is harmless because
            the next target was in sight of the virtual goal when the chain was built; an
            obstacle sensed since can hide it from a robot still half a metre short, and
            VFF then steers for the next target across that obstacle's corner (measured:
            the hidden SPSet05, a box beside a 1.2 m lane, a collision and a robot held
            below the box). The sensed map is the one the sensed check keeps (cells at most
            ``sensed_check_every`` steps old; with that check off, nothing is sensed and
            this test passes). False: ``hvff``'s reach.
        vo_descent: The virtual obstacle (``HVFFExtensions.safe_vo``) must leave VFF's
            descent toward the first virtual goal open, on the survey grid with the segment
            grown like an obstacle
            (:func:`~hvff_gym.policies.hvff.step3.safe_virtual_obstacle`, ``descent=True``),
            not only some path. Ours: a
            segment next to the robot that leaves a 0.6-0.8 m gap to a wall (connected on
            the grid, closed to VFF) held the robot below it through stall after stall,
            each re-plan placing it again (measured: the hidden SPSet05). False: ``hvff``'s
            check.
    """

    sensed_certainty: int = 6
    sensed_check_every: int = 5
    sensed_margin_m: float = SENSED_MARGIN_M
    max_sensed_replans: int = 30
    blocked_turn_rad_s: float = 1.0
    blocked_after_s: float = 1.0
    sighted_reach: bool = True
    vo_descent: bool = True

    def __post_init__(self) -> None:
        c = self.sensed_certainty
        if not (isinstance(c, int) and not isinstance(c, bool) and c >= 1):
            raise ValueError(f"StallParams.sensed_certainty must be an int >= 1, got {c!r}")
        for name in ("sensed_check_every", "max_sensed_replans"):
            e = getattr(self, name)
            if not (isinstance(e, int) and not isinstance(e, bool) and e >= 0):
                raise ValueError(f"StallParams.{name} must be an int >= 0 (0: off), got {e!r}")
        for name in ("sighted_reach", "vo_descent"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"StallParams.{name} must be a bool, got {getattr(self, name)!r}")
        for name in ("sensed_margin_m", "blocked_turn_rad_s", "blocked_after_s"):
            m = getattr(self, name)
            if not (isinstance(m, (int, float)) and math.isfinite(m) and m >= 0.0):
                raise ValueError(f"StallParams.{name} must be a finite number >= 0, got {m!r}")


class HVFFPlusPolicy(HVFFPolicy):
    """``hvff`` whose re-plans use the a-priori map plus the obstacles sensed so far, and
    which re-plans as soon as those trap VFF (beyond the paper).

    Built on the paper's HVFF (Sections 4-5: Step II's survey and Step III, here along the
    way) and VFF's certainty grid (Section 3.1.1; Borenstein and Koren 1989, 1991). At every
    re-plan of :class:`~hvff_gym.policies.hvff.extended.HVFFPolicy`, Step II is redone on
    the a-priori map with the certainty-grid cells at or above ``stall.sensed_certainty``
    added as polygons (:meth:`sensed_obstacles`); then the re-plan runs as in ``hvff``
    (virtual goals from the robot's position, the grid path from the second stall on), on
    that map. Between re-plans, :meth:`current_target` asks the survey on the sensed map
    whether the way to the target is still open and re-plans (reason ``"sensed"``, not
    counted as a stall) when it closes; unknown space counts as free, the free-space
    assumption of planning in partially known worlds (Stentz 1994, "Optimal and efficient
    path planning for partially-known environments"). :meth:`_steer` adds the
    blocked-ahead turn (``StallParams.blocked_turn_rad_s``), :meth:`_reached` the sensed
    sight to the next target (``StallParams.sighted_reach``), :meth:`_safe_segment` the
    virtual obstacle's descent check (``StallParams.vo_descent``). A new episode starts
    from the a-priori map.

    Args:
        known_map: The a-priori map (known obstacles only).
        params: HVFF tuning.
        extensions: ``hvff``'s additions (:class:`HVFFExtensions`).
        stall: What is added; see :class:`StallParams`.

    Attributes:
        sensed_survey: The survey grid minus the cells sensed in this episode.
        sensed_replans: Re-plans of this episode called by :attr:`sensed_survey` (not
            counted in ``replans``, which are ``hvff``'s: stalls and targets).
    """

    name = "hvff+"
    information = "known-map"
    planner = "global"

    def __init__(
        self,
        known_map: KnownMap,
        params: HVFFParams | None = None,
        extensions: HVFFExtensions | None = None,
        stall: StallParams | None = None,
    ) -> None:
        self.stall = self.checked_params(stall, StallParams, "stall")
        self.base_map = known_map
        self._plan_serial = 0  # counts the plans adopted (HVFFLiteralPolicy._adopt)
        self._blocked_side = 0  # side of the point blocking the way ahead, 0: none
        self._blocked_steps = 0  # consecutive steps blocked ahead with the resultant in front
        super().__init__(known_map, params, extensions)
        self._blocked_after_steps = round(self.stall.blocked_after_s / known_map.drive.control_dt_s)
        self.sensed_survey = SensedSurvey(
            self.survey, known_map.robot_radius_m, self.stall.sensed_margin_m
        )
        self._sensed_mask = np.zeros(self.grid.values.shape, dtype=bool)  # cells passed on
        # How far the robot can travel between two _sense calls, with a metre to spare [m].
        every = max(self.stall.sensed_check_every, 1)
        self._travel_m = every * known_map.drive.control_dt_s * self._v_max + 1.0
        self._pose_xy = (0.0, 0.0)
        self.sensed_replans = 0
        self.sighted_holds = 0  # steps a virtual goal in reach was held: next target unseen
        self.vo_refusals = 0  # virtual-obstacle sizes the descent check refused
        self._sensed_key = (-1, -1)
        self._sensed_clear = True

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """New episode: back to the a-priori map."""
        if self.planning_map is not self.base_map:
            self._map_for(self.base_map)
        self.sensed_survey.reset()
        self._sensed_mask.fill(False)
        self.sensed_replans = 0
        self.sighted_holds = 0
        self.vo_refusals = 0
        self._sensed_key = (-1, -1)
        self._sensed_clear = True
        self._blocked_side = 0
        self._blocked_steps = 0
        super().reset(observation, info, seed=seed)

    def episode_counters(self) -> dict[str, int]:
        """``hvff``'s counts with ``sensed_replans``, the re-plans the sensed map called
        (not in ``replans``; ``len(plan_history()) == 1 + replans + sensed_replans``),
        ``sighted_holds`` and ``vo_refusals`` (how often ``StallParams.sighted_reach`` and
        ``vo_descent`` fired), in :data:`~hvff_gym.policies.base.COUNTER_KEYS` order."""
        counters = super().episode_counters()
        counters["sensed_replans"] = self.sensed_replans
        counters["sighted_holds"] = self.sighted_holds
        counters["vo_refusals"] = self.vo_refusals
        return {k: counters[k] for k in COUNTER_KEYS if k in counters}

    def current_target(self, observation: np.ndarray, info: Info) -> Vector:
        """``hvff``'s target (Step III along the way), and the sensed map's check.

        Every ``stall.sensed_check_every`` steps with new sensed cells or a new target, the
        descent toward the current target is walked on the sensed map
        (:meth:`~hvff_gym.policies.hvff.sensed.SensedSurvey.trapped`). It re-plans when the
        verdict turns from clear to trapped: new sensor data closed the way, or the next
        target lies behind what was sensed. A target starts clear, but after a re-plan the
        verdict for the new plan's first target is taken at once, so a plan that the sensed
        map already calls trapped (its polygons and the cells disagree) is not re-planned
        again until the map changes its mind twice.
        """
        x, y, _ = info["pose"]
        self._pose_xy = (float(x), float(y))
        target = super().current_target(observation, info)
        every = self.stall.sensed_check_every
        if not every or self._steps % every or not self.ext.recheck:
            return target
        if self.sensed_replans >= self.stall.max_sensed_replans:
            return target
        key = (self._plan_serial, self.target_index)
        new_target = key != self._sensed_key
        if new_target:  # a new target of the same plan: it starts clear
            self._sensed_key, self._sensed_clear = key, True
        if not self._sense() and not new_target:
            return target  # nothing new, same target: judged already
        robot = self._pose_xy
        if not self.sensed_survey.trapped(robot, target):
            self._sensed_clear = True
            return target
        if not self._sensed_clear:
            return target
        gx, gy = info["goal"]
        goal = (float(gx), float(gy))
        self._replan(robot, goal, "sensed")
        self._tracked = self.target_index
        return self._target(goal)

    def _safe_segment(
        self, robot: Vector, goal: Vector, first_target: Vector
    ) -> tuple[Vector, Vector] | None:
        """``hvff``'s safe virtual obstacle; with ``StallParams.vo_descent``, one that
        leaves VFF's descent toward the first virtual goal open."""
        refused: list[tuple[Vector, Vector]] = []
        seg = safe_virtual_obstacle(
            self.survey,
            self.planning_map,
            robot,
            goal,
            first_target,
            self.stall.vo_descent,
            refused,
        )
        self.vo_refusals += len(refused)
        return seg

    def _reached(self, robot: Vector, goal: Vector) -> bool:
        """``hvff``'s reach, and (``StallParams.sighted_reach``) the next target in sight on
        the sensed map, unless the robot is within its radius of the virtual goal."""
        if not super()._reached(robot, goal):
            return False
        plan = self.plan
        assert plan is not None
        goals = plan.virtual_goals
        here = goals[self.target_index]
        if not self.stall.sighted_reach or math.dist(robot, here) < self.base_map.robot_radius_m:
            return True
        after = goals[self.target_index + 1] if self.target_index + 1 < len(goals) else goal
        if self.sensed_survey.in_sight(robot, after):
            return True
        self.sighted_holds += 1
        return False

    def _sense(self) -> int:
        """Add the certainty-grid cells that have reached the threshold since the last call
        to :attr:`sensed_survey`; how many survey cells are new.

        Only a hit raises a cell, and every hit lies within the sensor's range of where the
        robot was; calls come at most ``sensed_check_every`` steps apart (or at a re-plan),
        so the cells within range plus that travel (and a margin) of the robot are all
        that can be new, and only they are scanned.
        """
        g = self.grid
        x, y = self._pose_xy
        reach = self.max_range_m + self._travel_m
        r0, c0 = g.cell_index(x - reach, y - reach)
        r1, c1 = g.cell_index(x + reach, y + reach)
        window = g.values[r0 : r1 + 1, c0 : c1 + 1]
        seen = self._sensed_mask[r0 : r1 + 1, c0 : c1 + 1]
        fresh = window >= self.stall.sensed_certainty
        fresh &= ~seen
        rows, cols = np.nonzero(fresh)
        if rows.size == 0:
            return 0
        seen[rows, cols] = True
        rows, cols = rows + r0, cols + c0
        centres = np.stack(((cols + 0.5) * g.cell_m, (rows + 0.5) * g.cell_m), axis=1)
        return self.sensed_survey.add(centres)

    def _adopt(self, plan: HVFFPlan) -> None:
        super()._adopt(plan)
        self._plan_serial += 1

    def _replan(self, robot: Vector, goal: Vector, reason: str) -> None:
        """Step II again, on the a-priori map plus what has been sensed; then ``hvff``'s.

        ``reason="sensed"`` (the sensed map traps the descent toward the target) re-plans as
        a stall does, virtual goals forced, but is not counted as a stall (the grid-path
        escalation is for a chain VFF has failed to follow, which this is not) nor in
        ``replans``: it has its own budget, ``StallParams.max_sensed_replans``.

        The re-plan's entry in ``plan_ms`` includes the new map's Step II.
        """
        t0 = time.perf_counter()
        sensed = tuple(self.sensed_obstacles())
        self._map_for(
            dataclasses.replace(self.base_map, obstacles=self.base_map.obstacles + sensed)
        )
        map_ms = 1e3 * (time.perf_counter() - t0)
        if reason == "sensed":
            self.sensed_replans += 1
            self._adopt(self.make_plan(robot, goal, force_goals=True, replanned=True))
            self._best_m = math.inf
            self._best_step = self._steps
        else:
            super()._replan(robot, goal, reason)
        self.plan_ms[-1] += map_ms
        if self.stall.sensed_check_every:
            # The new plan's first target: its verdict on the sensed map now is the baseline.
            self._sense()
            self._sensed_key = (self._plan_serial, self.target_index)
            self._sensed_clear = not self.sensed_survey.trapped(robot, self._target(goal))

    # ------------------------------------------------------------------ VFF hooks

    def _free_distance(self, heading_rad: float, off_x: np.ndarray, off_y: np.ndarray) -> float:
        """VFF's free travel ahead; when it is within the stop distance, also which side of
        the heading the nearest point in the corridor lies on (+1 left, -1 right)."""
        free = super()._free_distance(heading_rad, off_x, off_y)
        self._blocked_side = 0
        if self.stall.blocked_turn_rad_s and free <= self.params.stop_distance_m:
            c, s = math.cos(heading_rad), math.sin(heading_rad)
            along = c * off_x + s * off_y
            lateral = c * off_y - s * off_x
            room = self._corridor_m * self._corridor_m - lateral * lateral
            in_way = (along > 0.0) & (room > 0.0)
            reach = along[in_way] - np.sqrt(room[in_way])
            self._blocked_side = 1 if lateral[in_way][int(np.argmin(reach))] >= 0.0 else -1
        return free

    def _steer(self, error_rad: float, free_m: float) -> tuple[float, float]:
        """VFF's steering law; blocked ahead with the resultant in front for
        ``StallParams.blocked_after_s``, turn on the spot away from the blocking point."""
        forward, turn = super()._steer(error_rad, free_m)
        if not (self._blocked_side and abs(error_rad) < 0.5 * math.pi):
            self._blocked_steps = 0
            return forward, turn
        self._blocked_steps += 1
        if self._blocked_steps <= self._blocked_after_steps:
            return forward, turn
        rate = min(self.stall.blocked_turn_rad_s, self._omega_max)
        return 0.0, -self._blocked_side * rate

    def sensed_obstacles(self) -> list[Obstacle]:
        """Certainty-grid cells at or above the threshold, merged into simple polygons.

        Cells within the robot's radius of each other are merged (the robot cannot pass
        between them), then simplified to half a grid cell (a hit cell places the surface no
        better than that), which halves the vertices of a staircase edge and with them the
        visibility graph's cost.
        """
        g = self.grid
        c = g.cell_m
        w, h = self.base_map.size_m
        rows, cols = np.nonzero(g.values >= self.stall.sensed_certainty)
        # The field's walls are on the a-priori map (Step I: the workspace's bounds), not
        # obstacles met on the way: the cells that reach the field's edge, where every hit
        # on a wall lands, are left out. Otherwise the walls of a corner, sensed, frame a
        # "pocket" (their hull minus them) that holds the robot, and Step III's virtual
        # obstacle keeps it in that corner (measured: the hidden SPSet05). A sensed obstacle
        # that touches a wall loses one cell there, a gap the robot cannot pass.
        # (half a cell of slack against float noise in (index + 1) * cell_m)
        far_x, far_y = w - 0.5 * c, h - 0.5 * c
        inside = (cols > 0) & (rows > 0) & ((cols + 1) * c < far_x) & ((rows + 1) * c < far_y)
        rows, cols = rows[inside], cols[inside]
        if rows.size == 0:
            return []
        # Runs of consecutive cells in a row as one box each (np.nonzero lists cells row by
        # row, columns ascending), so the union has a fraction of the pieces.
        new_run = np.ones(rows.size, dtype=bool)
        new_run[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1] + 1)
        starts = np.flatnonzero(new_run)
        ends = np.append(starts[1:], rows.size) - 1
        cells = shapely.box(
            cols[starts] * c, rows[starts] * c, (cols[ends] + 1) * c, (rows[starts] + 1) * c
        )
        half_gap = 0.5 * self.base_map.robot_radius_m
        merged = shapely.union_all(cells).buffer(half_gap, quad_segs=1)
        merged = merged.buffer(-half_gap, quad_segs=1).intersection(box(0.0, 0.0, w, h))
        out = []
        for poly in getattr(merged, "geoms", [merged]):
            if not isinstance(poly, Polygon) or poly.area < c * c:
                continue
            simple = Polygon(poly.exterior).simplify(0.5 * c)
            if isinstance(simple, Polygon) and simple.is_valid and not simple.is_empty:
                coords = tuple((float(px), float(py)) for px, py in simple.exterior.coords[:-1])
                if len(coords) >= 3:
                    out.append(Obstacle(vertices=coords, known=True))
        return out
