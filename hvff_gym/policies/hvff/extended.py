"""``hvff``: the paper's HVFF with Step II as a full survey and Step III along the way.

:class:`HVFFPolicy` keeps every part of ``hvff-literal``
(:class:`~hvff_gym.policies.hvff.policy.HVFFLiteralPolicy`): VFF (Models 20-27), the VGC
(Section 4.1.4.2), the virtual obstacle next to the robot (Section 4.1.2.2, Step 5). What it
adds, each switchable for the ablation (:class:`HVFFExtensions`):

* ``survey`` (Step II, Section 5): the areas prone to local minima are wherever the VFF
  field toward the target comes to rest away from it, found on the known map's grid
  (:class:`~hvff_gym.policies.hvff.step3.GridSurvey`), not only the concave pockets of
  obstacle groups. ``I_LS = 1`` when the robot's descent ends in such a basin (or when the
  literal mouth test fires).
* ``recheck`` (Step III along the way): the test is repeated whenever a target is reached, a
  virtual goal is skipped, or progress toward the target stalls; the virtual goals are then
  recomputed from where the robot is. From the second stall of an episode on, the virtual
  goals follow the known map's grid path instead, at a margin growing with every stall
  (escalation: the chain has not got VFF through): ``grid_fallback``.
* ``shortest_chain`` (VGC, Section 4.1.4.2): the virtual goals are the shortest path on the
  visibility graph of every known obstacle
  (:func:`~hvff_gym.policies.hvff.vgc.virtual_goal_chain`), a global plan, instead of the
  paper's greedy chain around the obstacle in the way
  (:func:`~hvff_gym.policies.hvff.vgc_greedy.greedy_virtual_goal_chain`, ``hvff-literal``'s).
* ``safe_vo`` (VOC): the virtual obstacle never seals the way to the first virtual goal
  (:func:`~hvff_gym.policies.hvff.step3.safe_virtual_obstacle`).
* ``tnso`` (``T_nso``, Section 4.1.4.1): robot and goal on opposite sides of a narrow opening
  means the way crosses it, on the line of sight or not; two virtual goals line the robot up
  with it and are not skipped.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning import DEFAULT_MARGIN_M, plan_path
from hvff_gym.planning.visibility import VisibilityGraph
from hvff_gym.policies.base import Info
from hvff_gym.policies.hvff.line_of_sight import line_of_sight_index
from hvff_gym.policies.hvff.policy import HVFFLiteralPolicy, HVFFParams, HVFFPlan
from hvff_gym.policies.hvff.step3 import (
    SURVEY_MARGIN_M,
    GridSurvey,
    opening_crossed,
    opening_goals,
    safe_virtual_obstacle,
)
from hvff_gym.policies.hvff.vgc import virtual_goal_chain
from hvff_gym.policies.hvff.vgc_greedy import ObstaclePerimeters, greedy_virtual_goal_chain
from hvff_gym.policies.hvff.voc import VirtualObstacle
from hvff_gym.policies.vff import Vector


@dataclass(frozen=True)
class HVFFExtensions:
    """What :class:`HVFFPolicy` adds to ``hvff-literal``; all off is ``hvff-literal``'s
    behaviour (not its code path: use that policy for the bitwise reading).

    Attributes:
        survey: Step II on the grid: a descent basin on the way is a trap.
        recheck: Step III at every target reached or skipped and on a stall.
        safe_vo: The virtual obstacle is checked against the free space.
        tnso: ``T_nso`` from the way to the goal, with two aligning virtual goals.
        shortest_chain: The virtual goals are the shortest path on the visibility graph of
            every known obstacle; False: the paper's greedy chain around the obstacle in the
            way (Section 4.1.4.2, ``hvff-literal``'s), at the same graded clearances.
        grid_fallback: From the second stall of an episode on, the virtual goals follow the
            known map's grid path (beyond the paper); False: every stall re-plans with the
            chain. Only ``recheck`` re-plans on a stall, so it needs that.
        stall_s: No progress of ``stall_progress_m`` toward the target for this long is a
            stall [s]. Ours, 8: VFF swinging round a convex obstacle keeps closing in.
        stall_progress_m: See ``stall_s`` [m]. Ours, 0.5: one robot diameter.
        opening_lead_m: Distance of the aligning virtual goals before and after a narrow
            opening [m]; None: two robot diameters.
        max_replans: Re-plans per episode at most. Ours, 12.
    """

    survey: bool = True
    recheck: bool = True
    safe_vo: bool = True
    tnso: bool = True
    shortest_chain: bool = True
    grid_fallback: bool = True
    stall_s: float = 8.0
    stall_progress_m: float = 0.5
    opening_lead_m: float | None = None
    max_replans: int = 12

    def __post_init__(self) -> None:
        for name in ("stall_s", "stall_progress_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(
                    f"HVFFExtensions.{name} must be a finite number > 0, got {value!r}"
                )
        if self.opening_lead_m is not None and not self.opening_lead_m > 0:
            raise ValueError(
                f"HVFFExtensions.opening_lead_m must be > 0 or None, got {self.opening_lead_m!r}"
            )
        if not (isinstance(self.max_replans, int) and self.max_replans >= 0):
            raise ValueError(
                f"HVFFExtensions.max_replans must be an int >= 0, got {self.max_replans!r}"
            )


class HVFFPolicy(HVFFLiteralPolicy):
    """HVFF (paper sections 4-5) with the full Step II survey and Step III along the way.

    Args:
        known_map: The a-priori map (known obstacles only).
        params: HVFF tuning, as ``hvff-literal``'s (:class:`HVFFParams`).
        extensions: What is added; see :class:`HVFFExtensions`.

    Attributes:
        replans: Re-plans made in this episode.
        plan_ms: Wall-clock time of every plan of the episode [ms].
    """

    name = "hvff"
    information = "known-map"
    planner = "global"

    def __init__(
        self,
        known_map: KnownMap,
        params: HVFFParams | None = None,
        extensions: HVFFExtensions | None = None,
    ) -> None:
        self.ext = self.checked_params(extensions, HVFFExtensions, "extensions")
        super().__init__(known_map, params)  # Step II on the map: _map_for
        dt = known_map.drive.control_dt_s
        self._stall_steps = max(1, round(self.ext.stall_s / dt))
        self._barrier = -1  # index of a virtual goal not to skip past (T_nso), -1: none
        self._stalls = 0  # stall re-plans in this episode
        self.replans = 0
        self.plan_ms: list[float] = []
        self._best_m = math.inf
        self._best_step = 0
        self._tracked = -1

    # ------------------------------------------------------------------ planning

    def _map_for(self, known_map: KnownMap) -> None:
        """Step II on ``known_map``: ``hvff-literal``'s pockets, openings and graph, the
        grid survey, and the chain's graphs."""
        super()._map_for(known_map)
        self.survey = GridSurvey(known_map)
        r = known_map.robot_radius_m
        polys = [o.polygon for o in known_map.obstacles]
        # The chain's legs keep the survey margin (then half of it) beyond the radius, so
        # that no leg threads a gap VFF's repulsion will not let it through (a corner gap of
        # a U of separate bars); the literal graphs (legs at the radius) are the fallback.
        d = self.graph.clearance_m
        # Built on first use (most plans need the first only; a re-plan of hvff+ on a
        # sensed map would otherwise pay for all four).
        margins = (SURVEY_MARGIN_M, 0.5 * SURVEY_MARGIN_M)
        self._chain_builders: list[Callable[[], VisibilityGraph]] = [
            functools.partial(
                VisibilityGraph, polys, known_map.size_m, r + m, clearance_m=max(d, r + m)
            )
            for m in margins
        ]
        graph = self.graph
        self._chain_builders += [
            lambda: graph,
            functools.partial(VisibilityGraph.from_scene, known_map.scene(), clearance_m=r),
        ]
        self._chain_graphs: dict[int, VisibilityGraph] = {}
        # The greedy chain's perimeters at the same clearances (shortest_chain off).
        self._perimeter_builders: list[Callable[[], ObstaclePerimeters]] = [
            functools.partial(
                ObstaclePerimeters, polys, known_map.size_m, r + m, clearance_m=max(d, r + m)
            )
            for m in margins
        ]
        self._perimeter_builders += [
            lambda: self.perimeters,
            functools.partial(ObstaclePerimeters.from_scene, known_map.scene(), clearance_m=r),
        ]
        self._chain_perimeters: dict[int, ObstaclePerimeters] = {}
        passable = 2.0 * (r + SURVEY_MARGIN_M)
        self.passable_openings = tuple(o for o in self.openings if o.width_m >= passable)

    def _chain(self, a: Vector, b: Vector) -> list[Vector] | None:
        """The VGC's chain (Section 4.1.4.2) from ``a`` to ``b``: the shortest path on the
        first of :meth:`chain_graphs` that joins them (``shortest_chain``), else the greedy
        chain on the first of :meth:`chain_perimeters` that finds one."""
        if self.ext.shortest_chain:
            for graph in self.chain_graphs():
                chain = virtual_goal_chain(graph, a, b)
                if chain is not None:
                    return list(chain.virtual_goals)
            return None
        for perimeters in self.chain_perimeters():
            greedy = greedy_virtual_goal_chain(perimeters, a, b)
            if greedy is not None:
                return list(greedy.virtual_goals)
        return None

    def chain_graphs(self) -> Iterator[VisibilityGraph]:
        """The VGC's graphs, in the order :meth:`_chain` tries them: the known obstacles
        grown by the survey margin, by half of it, the literal graph, and the radius alone;
        each built the first time it is needed on the current map."""
        for k, build in enumerate(self._chain_builders):
            if k not in self._chain_graphs:
                self._chain_graphs[k] = build()
            yield self._chain_graphs[k]

    def chain_perimeters(self) -> Iterator[ObstaclePerimeters]:
        """The greedy chain's perimeters at :meth:`chain_graphs`' clearances, in the same
        order, each built the first time it is needed on the current map."""
        for k, build in enumerate(self._perimeter_builders):
            if k not in self._chain_perimeters:
                self._chain_perimeters[k] = build()
            yield self._chain_perimeters[k]

    def _grid_goals(self, robot: Vector, goal: Vector, margin_m: float) -> list[Vector] | None:
        """Virtual goals along the known map's shortest grid path at ``margin_m`` beyond the
        radius (less if none exists there): the stall escalation."""
        try:
            path = plan_path(self.planning_map.scene(), robot, goal, margin_m=margin_m)
        except ValueError:
            return None
        return [(float(x), float(y)) for x, y in path.points[1:-1]]

    def make_plan(
        self, robot: Vector, goal: Vector, force_goals: bool = False, replanned: bool = False
    ) -> HVFFPlan:
        """Steps II-III from ``robot``: the trap tests, the virtual obstacle and goals."""
        t0 = time.perf_counter()
        ext = self.ext
        i_ls = line_of_sight_index(self.pockets, robot, goal)
        if ext.survey and not i_ls:
            i_ls = int(self.survey.trapped(robot, goal))
        goals: list[Vector] = []
        from_grid = False
        barrier = -1
        # From the second stall on, the chain has not got VFF through: follow the known
        # map's grid path instead, at a margin that grows by 0.1 m a stall (up to 0.65 m)
        # so that a passage VFF could not take is given up for a wider one.
        escalate = ext.grid_fallback and force_goals and self._stalls >= 2
        if i_ls or force_goals:
            margin = min(DEFAULT_MARGIN_M + 0.1 * (self._stalls - 2), 0.65)
            chain = self._grid_goals(robot, goal, margin) if escalate else self._chain(robot, goal)
            goals = chain or []
            from_grid = escalate and bool(goals)
        t_nso = 0
        if ext.tnso:
            crossed = opening_crossed(self.passable_openings, [robot, *goals, goal])
            if crossed is not None:
                opening, leg = crossed
                before = ([robot, *goals])[leg]
                lead = ext.opening_lead_m or 2.0 * self.planning_map.robot_diameter_m
                pair = opening_goals(opening, before, self.sight, lead)
                if pair is not None:
                    t_nso = 1
                    head = self._chain(robot, pair[0]) or []
                    tail = self._chain(pair[1], goal) or []
                    goals = [*head, pair[0], pair[1], *tail]
                    from_grid = False  # the chains round the opening replace the grid path
                    barrier = len(head)
        vo = None
        if i_ls and goals:
            seg = None
            if ext.safe_vo:
                seg = self._safe_segment(robot, goal, goals[0])
            else:
                seg = _literal_segment(self.planning_map.robot_diameter_m, robot, goal)
            if seg is not None:
                # A survey trap need not be a Step II pocket, so the VO records none.
                vo = VirtualObstacle(centre=_mid(seg), segment=seg, placement="robot", pocket=None)  # type: ignore[arg-type]
        f_voc = int(vo is not None)
        if not self.hvff_params.virtual_obstacle:
            vo = None  # the ablation: f_voc stands, nothing repels
        self._barrier = barrier
        self.plan_ms.append(1e3 * (time.perf_counter() - t0))
        return HVFFPlan(
            robot=robot,
            goal=goal,
            i_ls=i_ls,
            t_nso=t_nso,
            f_voc=f_voc,
            virtual_obstacle=vo,
            virtual_goals=tuple(goals),
            pockets=self.pockets,
            openings=self.openings,
            replanned=replanned,
            grid_fallback=(True,) * len(goals) if from_grid else (),
        )

    def _safe_segment(
        self, robot: Vector, goal: Vector, first_target: Vector
    ) -> tuple[Vector, Vector] | None:
        """``safe_vo``'s virtual obstacle (:func:`safe_virtual_obstacle`)."""
        return safe_virtual_obstacle(self.survey, self.planning_map, robot, goal, first_target)

    def _replan(self, robot: Vector, goal: Vector, reason: str) -> None:
        self.replans += 1
        self._stalls += reason == "stall"
        self._adopt(self.make_plan(robot, goal, force_goals=reason == "stall", replanned=True))
        self._best_m = math.inf
        self._best_step = self._steps

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """New episode: Steps II-III from the start pose."""
        self._barrier = -1
        self._stalls = 0
        self.replans = 0
        self.plan_ms = []
        self._best_m = math.inf
        self._best_step = 0
        self._tracked = -1
        super().reset(observation, info, seed=seed)

    def episode_counters(self) -> dict[str, int]:
        """``hvff-literal``'s counts with this episode's re-plans: ``replans`` (on a stall
        or a target reached or skipped) and ``stalls`` (of those, on a stall)."""
        counters = super().episode_counters()
        counters["replans"] = self.replans
        counters["stalls"] = self._stalls
        return counters

    def current_target(self, observation: np.ndarray, info: Info) -> Vector:
        """The current virtual goal (Step V), with Step III's re-checks along the way."""
        plan = self.plan
        gx, gy = info["goal"]
        goal = (float(gx), float(gy))
        x, y, _ = info["pose"]
        robot = (float(x), float(y))
        if plan is None or plan.goal != goal:
            self._adopt(self.make_plan(robot, goal))
            plan = self.plan
            assert plan is not None
        goals = plan.virtual_goals
        before = self.target_index
        while self.target_index < len(goals) and self._reached(robot, goal):
            self.target_index += 1
        barrier = self._barrier
        if (
            self.target_index < len(goals)
            and self.target_index != barrier
            and self._steps % self.hvff_params.sight_check_every == 0
        ):
            last = len(goals) if barrier < self.target_index else barrier
            later = self._sight_targets[self.target_index + 1 : last + 1]
            seen = self.sight.visible_from(robot, later, targets_clear=True)
            if seen.any():
                self.target_index += 1 + int(np.flatnonzero(seen)[-1])
        can_replan = self.ext.recheck and self.replans < self.ext.max_replans
        # A target reached or skipped, the real goal next: is the way to it clear?
        if (
            can_replan
            and self.ext.survey
            and self.target_index != before
            and self.target_index >= len(goals)
            and self.survey.trapped(robot, goal)
        ):
            self._replan(robot, goal, "target")
            return self._target(goal)
        target = self._target(goal)
        if self._tracked != self.target_index:
            self._tracked, self._best_m, self._best_step = self.target_index, math.inf, self._steps
        d = math.dist(robot, target)
        if d < self._best_m - self.ext.stall_progress_m or self._best_m == math.inf:
            self._best_m, self._best_step = d, self._steps
        elif can_replan and self._steps - self._best_step > self._stall_steps:
            self._replan(robot, goal, "stall")
            self._tracked = self.target_index
            return self._target(goal)
        return target

    def _reached(self, robot: Vector, goal: Vector) -> bool:
        """Whether the current virtual goal counts as reached: the robot's centre within
        ``virtual_goal_reached_m`` of it (``hvff+`` also asks the sensed map)."""
        plan = self.plan
        assert plan is not None
        target = plan.virtual_goals[self.target_index]
        return math.dist(robot, target) < self.hvff_params.virtual_goal_reached_m

    def _target(self, goal: Vector) -> Vector:
        plan = self.plan
        assert plan is not None
        if self.target_index >= len(plan.virtual_goals):
            return goal
        return plan.virtual_goals[self.target_index]


def _mid(seg: tuple[Vector, Vector]) -> Vector:
    (ax, ay), (bx, by) = seg
    return (0.5 * (ax + bx), 0.5 * (ay + by))


def _literal_segment(dia: float, robot: Vector, goal: Vector) -> tuple[Vector, Vector] | None:
    """``hvff-literal``'s virtual obstacle: across the line of sight, one diameter ahead,
    one diameter to either side (the ablation without ``safe_vo``)."""
    length = math.dist(robot, goal)
    if length <= dia:
        return None
    ux, uy = (goal[0] - robot[0]) / length, (goal[1] - robot[1]) / length
    cx, cy = robot[0] + dia * ux, robot[1] + dia * uy
    return ((cx - dia * uy, cy + dia * ux), (cx + dia * uy, cy - dia * ux))
