"""Step V of the paper (Section 5), read literally: ``hvff-literal``, VFF driven by the VOC
and the VGC with the trap tests made once, at the start.

:class:`HVFFLiteralPolicy` is the reading that reaches 100 % on the reconstructed
workspaces and fails the trap families of issue 12; it is kept unchanged, bit for bit, as
``hvff-literal``. The shipped ``hvff``
(:class:`~hvff_gym.policies.hvff.extended.HVFFPolicy`) extends it.

The paper's Steps I-V (section 5) on the robot's sensors and a-priori map:

* Step I: the workspace is the env's ``KnownMap`` (bounds, known obstacles).
* Step II: at construction, the areas prone to local minima are mapped automatically:
  the concave pockets of each known obstacle and of each group of obstacles closer than the
  robot's diameter, each with its mouth ``p-p'``
  (:func:`~hvff_gym.policies.hvff.survey.find_pockets`), and the narrow openings between
  obstacles (:func:`~hvff_gym.policies.hvff.survey.find_narrow_openings`).
* Step III: at the start of an episode, ``I_LS`` (does the line of sight ``o-o'`` from robot
  to goal cross a mouth going into a trap?) and ``T_nso`` (are robot and goal on opposite
  sides of a narrow opening?). Neither: Step IV, plain VFF.
* VOC (sections 4.1.1-4.1.2): if ``I_LS = 1``, a virtual obstacle is placed on the line of
  sight right next to the robot (the paper's default; ``virtual_obstacle_placement="mouth"``
  puts it on ``p-p'``, the farthest the paper allows) and ``f_voc = 1``. It repels exactly
  like sensed cells of the certainty grid (Models 22-25).
* VGC (sections 4.1.3-4.1.4.2): if ``f_voc = 1`` or ``T_nso = 1``, virtual goals are placed
  as Section 4.1.4.2 places them: backtracking from the real goal, skirting the perimeter
  of the obstacle in the way, each virtual goal the last perimeter point (``d`` from a
  vertex) still visible from the one before (``V_rg``), until the robot sees the last one
  (``V_mr = 0``): the greedy chain of :mod:`hvff_gym.policies.hvff.vgc_greedy`, which
  documents what the text leaves open. If it finds none (every side closed), Step V runs
  plain VFF to the goal. (``hvff`` uses the visibility graph's shortest chain instead,
  ``HVFFExtensions.shortest_chain``.)
* Step V: VFF attracts toward the current virtual goal, moving on when it is reached or when
  a later one (or the real goal) comes into sight of the robot; the real goal last. "In
  sight" here means the segment keeps the virtual-goal clearance ``d`` from the known
  obstacles, not just the robot radius: a sight line that grazes both sides of a narrow gap
  diagonally is one VFF cannot follow.
  Unknown obstacles are avoided by the VFF from the sensors alone.

:class:`~hvff_gym.policies.hvff.plus.HVFFPlusPolicy` (``"hvff+"``) adds stall detection and
re-planning, beyond the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.visibility import FreeSpace, VisibilityGraph
from hvff_gym.policies.base import Info, PlanSummary
from hvff_gym.policies.hvff.line_of_sight import (
    line_of_sight_index,
    mouth_crossings,
    narrow_opening_index,
    pocket_containing,
    robot_trapped_inside,
)
from hvff_gym.policies.hvff.survey import (
    NarrowOpening,
    Pocket,
    find_narrow_openings,
    find_pockets,
)
from hvff_gym.policies.hvff.vgc_greedy import ObstaclePerimeters, greedy_virtual_goal_chain
from hvff_gym.policies.hvff.voc import Placement, VirtualObstacle, place_virtual_obstacle
from hvff_gym.policies.vff import Vector, VFFParams, VFFPolicy


@dataclass(frozen=True)
class HVFFParams:
    """Parameters of :class:`HVFFPolicy`.

    Attributes:
        vff: The underlying VFF's parameters (section 3.1).
        virtual_obstacle_placement: ``"robot"``: on the line of sight right next to the
            robot (the paper's choice, Figs 3a-3b); ``"mouth"``: on the mouth ``p-p'``, the
            farthest the paper allows (section 4.1.1).
        virtual_goal_clearance_m: Clearance ``d`` of each virtual goal from every known
            obstacle [m]; None: one robot diameter. The paper asks ``d >= 0.5 dia_robot``
            (section 4.1.4.2); at exactly that the robot touches the obstacle when it stands
            on the virtual goal, and VFF's repulsion keeps it from getting there.
        virtual_goal_reached_m: A virtual goal counts as reached within this distance of
            the robot's centre [m]. Ours, 0.5: the repulsion of the obstacle it skirts keeps
            the robot a little off it; moving on early is harmless because the next one is
            in sight (that is how the chain was built).
        virtual_obstacle_certainty: Certainty of each point of the rasterised virtual
            obstacle. Ours: the grid's cap (15), so it repels like a solidly sensed wall.
        sight_check_every: Check every this many steps whether a later virtual goal or the
            goal is in sight (a vectorised shapely test, about 0.1 ms). Ours, 2: moving on
            0.1 s late is nothing next to the seconds between virtual goals, and it halves
            the cost.
        virtual_obstacle: Whether the virtual obstacle is placed (Section 4.1.2.2, Step 5).
            False is an ablation: the VOC still decides ``f_voc`` (and with it whether
            virtual goals are needed, Section 4.1.4.1) but nothing repels.
    """

    vff: VFFParams = field(default_factory=VFFParams)
    virtual_obstacle_placement: Placement = "robot"
    virtual_goal_clearance_m: float | None = None
    virtual_goal_reached_m: float = 0.5
    virtual_obstacle_certainty: float = 15.0
    sight_check_every: int = 2
    virtual_obstacle: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.vff, VFFParams):
            raise TypeError(f"HVFFParams.vff must be a VFFParams, got {type(self.vff).__name__}")
        if self.virtual_obstacle_placement not in ("robot", "mouth"):
            raise ValueError(
                f"HVFFParams.virtual_obstacle_placement must be 'robot' or "
                f"'mouth', got {self.virtual_obstacle_placement!r}"
            )
        d = self.virtual_goal_clearance_m
        if d is not None and not (math.isfinite(d) and d > 0):
            raise ValueError(f"HVFFParams.virtual_goal_clearance_m must be > 0 or None, got {d!r}")
        for name in ("virtual_goal_reached_m", "virtual_obstacle_certainty"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"HVFFParams.{name} must be a finite number > 0, got {value!r}")
        if not isinstance(self.sight_check_every, int) or self.sight_check_every < 1:
            raise ValueError(
                f"HVFFParams.sight_check_every must be an int >= 1, got {self.sight_check_every!r}"
            )
        if not isinstance(self.virtual_obstacle, bool):
            raise TypeError(
                f"HVFFParams.virtual_obstacle must be a bool, got {self.virtual_obstacle!r}"
            )


@dataclass(frozen=True)
class HVFFPlan:
    """The outcome of Steps II-III and the VOC/VGC at one (re-)planning.

    Attributes:
        robot: Robot position when planned [m].
        goal: The real goal [m].
        i_ls: ``I_LS``: the line of sight enters a trap (section 4.1.2.1).
        t_nso: ``T_nso``: robot and goal on opposite sides of a narrow opening (4.1.4.1).
        f_voc: Whether the virtual obstacle module was activated.
        virtual_obstacle: The virtual obstacle, if any.
        virtual_goals: The virtual goals in the order the robot visits them.
        pockets: The pockets (Step II) the plan was made with.
        openings: The narrow openings (Step II).
        replanned: Whether this plan came from a stall (``hvff+``) rather than the start.
        grid_fallback: Per virtual goal, whether it lies on ``hvff``'s grid-path fallback
            (``HVFFExtensions.grid_fallback``) rather than on a VGC chain; empty: none does.
    """

    robot: Vector
    goal: Vector
    i_ls: int
    t_nso: int
    f_voc: int
    virtual_obstacle: VirtualObstacle | None
    virtual_goals: tuple[Vector, ...]
    pockets: tuple[Pocket, ...] = field(repr=False)
    openings: tuple[NarrowOpening, ...] = field(repr=False)
    replanned: bool = False
    grid_fallback: tuple[bool, ...] = ()


class HVFFLiteralPolicy(VFFPolicy):
    """HVFF navigation (paper sections 4-5) read literally: VFF plus virtual obstacles and
    virtual goals, the trap tests made once, from the start (``hvff-literal``).

    Args:
        known_map: The a-priori map (known obstacles only).
        params: Tuning; see :class:`HVFFParams`.

    Attributes:
        hvff_params: The HVFF parameters (``params`` holds the VFF ones).
        pockets: Step II's pockets of the a-priori map, each with its mouth.
        openings: Step II's narrow openings.
        plan: The current :class:`HVFFPlan` (None before ``reset``); the benchmark reads
            it through :meth:`plan_summary` (a
            :class:`~hvff_gym.policies.base.PlanReporter`).
        target_index: Index of the current virtual goal; ``len(virtual_goals)`` once the
            real goal is the target.

    For the benchmark, :meth:`episode_counters` and :meth:`plan_history` report what the
    episode's plans did.
    """

    name = "hvff-literal"
    information = "known-map"
    planner = "global"

    def __init__(self, known_map: KnownMap, params: HVFFParams | None = None) -> None:
        params = self.checked_params(params, HVFFParams)
        super().__init__(known_map, params.vff)
        self.hvff_params = params
        self._map_for(known_map)
        self.plan: HVFFPlan | None = None
        self.target_index = 0
        self._vo_points = np.zeros((0, 2))
        self._vo_certainty = np.zeros(0)
        self._steps = 0
        self._planner_steps = 0
        self._fallback_steps = 0
        self._plan_history: list[PlanSummary] = []

    def _map_for(self, known_map: KnownMap) -> None:
        """Step II on ``known_map``: pockets, openings and the visibility graph."""
        self.planning_map = known_map
        self.pockets = find_pockets(known_map)
        self.openings = find_narrow_openings(known_map)
        d = self.hvff_params.virtual_goal_clearance_m
        self.graph = VisibilityGraph.from_scene(known_map.scene(), clearance_m=d)
        # Moving on to a later virtual goal needs a wider sight line than placing one: a
        # segment that just keeps the robot radius may run diagonally through a narrow gap,
        # which VFF's repulsion from both sides will not let the robot follow. So a later
        # target counts as in sight when the segment keeps the clearance d.
        self.sight = FreeSpace(
            [o.polygon for o in known_map.obstacles], known_map.size_m, self.graph.clearance_m
        )
        self._perimeters: ObstaclePerimeters | None = None

    @property
    def perimeters(self) -> ObstaclePerimeters:
        """The known obstacles' perimeters the greedy chain walks, at the graph's ``d``
        (built the first time a chain is asked for on the current map)."""
        if self._perimeters is None:
            self._perimeters = ObstaclePerimeters.from_scene(
                self.planning_map.scene(), clearance_m=self.graph.clearance_m
            )
        return self._perimeters

    # ------------------------------------------------------------------ planning

    def make_plan(
        self, robot: Vector, goal: Vector, force_goals: bool = False, replanned: bool = False
    ) -> HVFFPlan:
        """Steps III and V's set-up: I_LS, T_nso, the virtual obstacle and virtual goals.

        Args:
            robot: Robot position [m].
            goal: The real goal [m].
            force_goals: Place virtual goals even if neither I_LS nor T_nso calls for them
                (``hvff+`` after a stall: the stall is the evidence of a trap).
            replanned: Recorded in the plan.
        """
        km = self.planning_map
        i_ls = line_of_sight_index(self.pockets, robot, goal)
        t_nso = narrow_opening_index(self.openings, robot, goal)
        vo = None
        if i_ls:
            pocket = self._trap_pocket(robot, goal)
            if pocket is not None:
                placement = self.hvff_params.virtual_obstacle_placement
                if placement == "mouth" and pocket_containing([pocket], robot) is not None:
                    placement = "robot"  # inside the pocket already: only "robot" applies
                vo = place_virtual_obstacle(km, robot, goal, pocket, placement)
        f_voc = int(vo is not None)
        if not self.hvff_params.virtual_obstacle:
            vo = None  # the ablation: f_voc stands, nothing repels
        goals: tuple[Vector, ...] = ()
        if f_voc or t_nso or force_goals:
            # Section 4.1.4.2 as written (Steps 1-4, V_rg, d, V_mr): the greedy chain. None
            # (every side closed): plain VFF, the paper has nothing else.
            chain = greedy_virtual_goal_chain(self.perimeters, robot, goal)
            if chain is not None:
                goals = tuple(chain.virtual_goals)
        return HVFFPlan(
            robot=robot,
            goal=goal,
            i_ls=i_ls,
            t_nso=t_nso,
            f_voc=f_voc,
            virtual_obstacle=vo,
            virtual_goals=goals,
            pockets=self.pockets,
            openings=self.openings,
            replanned=replanned,
        )

    def _trap_pocket(self, robot: Vector, goal: Vector) -> Pocket | None:
        """The pocket that set ``I_LS``, in :func:`line_of_sight_index`'s order: the
        nearest whose mouth the line of sight crosses into its frame, else the first that
        holds the robot with the line of sight meeting its frame. Not merely the first pocket
        holding the robot: with nested pockets (a small U in a big one's pocket) that one
        need not trap the line of sight, and no virtual obstacle could be placed for it."""
        for crossing in mouth_crossings(self.pockets, robot, goal):
            if crossing.entering and crossing.blocked:
                return crossing.pocket
        return next((k for k in self.pockets if robot_trapped_inside(k, robot, goal)), None)

    def _adopt(self, plan: HVFFPlan) -> None:
        self.plan = plan
        self.target_index = 0
        self._plan_history.append(_summary(plan))
        # Sight-line end points, checked every step: the virtual goals (graph nodes, already
        # at clearance d) and the goal, pushed out of the clearance band once here.
        self._sight_targets = np.array(
            [*plan.virtual_goals, self.sight.pushed_out(plan.goal)], dtype=np.float64
        ).reshape(-1, 2)
        vo = plan.virtual_obstacle
        if vo is None:
            self._vo_points = np.zeros((0, 2))
            self._vo_certainty = np.zeros(0)
            return
        # Rasterise the virtual obstacle into points one grid cell apart, each acting as a
        # fully certain cell (Models 22-25).
        (ax, ay), (bx, by) = vo.segment
        n = max(2, math.ceil(math.hypot(bx - ax, by - ay) / self.params.cell_m) + 1)
        t = np.linspace(0.0, 1.0, n)
        self._vo_points = np.stack((ax + t * (bx - ax), ay + t * (by - ay)), axis=1)
        self._vo_certainty = np.full(n, self.hvff_params.virtual_obstacle_certainty)

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """New episode: empty grid; Steps III-V planned from the start pose and goal."""
        super().reset(observation, info, seed=seed)
        self._steps = 0
        self._planner_steps = 0
        self._fallback_steps = 0
        self._plan_history = []
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        self._adopt(self.make_plan((float(x), float(y)), (float(gx), float(gy))))

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """Step V: VFF toward the current virtual goal (or the goal), with the VO's push."""
        self._steps += 1
        action = super().act(observation, info)
        # What this step steered toward (current_target ran inside act, a re-plan included).
        plan = self.plan
        if plan is not None and self.target_index < len(plan.virtual_goals):
            self._planner_steps += 1
            if plan.grid_fallback and plan.grid_fallback[self.target_index]:
                self._fallback_steps += 1
        return action

    def plan_summary(self) -> PlanSummary | None:
        """The current plan's virtual goals and virtual obstacle (:class:`PlanReporter`);
        None before the first :meth:`reset`."""
        return None if self.plan is None else _summary(self.plan)

    def plan_history(self) -> list[PlanSummary]:
        """The summary of every plan this episode adopted, in order: the first (at
        :meth:`reset`), every re-plan, and a plan for a new goal without a reset."""
        return list(self._plan_history)

    def episode_counters(self) -> dict[str, int]:
        """This episode's counts (reset by :meth:`reset`).

        ``replans`` (``hvff``'s re-plans on a stall or a target reached), ``stalls`` (of
        those, the stall ones) and ``sensed_replans`` (``hvff+``'s on sensed obstacles) are 0
        here: ``hvff-literal`` plans once. ``planner_steps`` counts the control steps that
        steered toward a virtual goal rather than the real goal, ``fallback_steps`` those
        of them toward a goal of ``hvff``'s grid-path fallback.
        """
        return {
            "replans": 0,
            "stalls": 0,
            "sensed_replans": 0,
            "fallback_steps": self._fallback_steps,
            "planner_steps": self._planner_steps,
        }

    # ------------------------------------------------------------------ VFF hooks

    def current_target(self, observation: np.ndarray, info: Info) -> Vector:
        """The current virtual goal, advanced when reached or when a later one is in sight."""
        plan = self.plan
        gx, gy = info["goal"]
        goal = (float(gx), float(gy))
        if plan is None or plan.goal != goal:  # no reset, or a new goal: plan now
            x, y, _ = info["pose"]
            self._adopt(self.make_plan((float(x), float(y)), goal))
            plan = self.plan
            assert plan is not None
        goals = plan.virtual_goals
        if self.target_index >= len(goals):
            return goal
        x, y, _ = info["pose"]
        robot = (float(x), float(y))
        reach = self.hvff_params.virtual_goal_reached_m
        while self.target_index < len(goals) and math.dist(robot, goals[self.target_index]) < reach:
            self.target_index += 1
        if self.target_index < len(goals) and self._steps % self.hvff_params.sight_check_every == 0:
            # The farthest of the later virtual goals (the real goal last) in sight wins.
            later = self._sight_targets[self.target_index + 1 :]
            seen = self.sight.visible_from(robot, later, targets_clear=True)
            if seen.any():
                self.target_index += 1 + int(np.flatnonzero(seen)[-1])
        if self.target_index >= len(goals):
            return goal
        return goals[self.target_index]

    def extra_sources(
        self, x: float, y: float, heading_rad: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The virtual obstacle's points, until the robot moves on from the first virtual
        goal: its job is to keep the robot off its initial course into the trap."""
        if self.target_index == 0 and self._vo_points.shape[0]:
            return self._vo_points, self._vo_certainty
        return np.zeros((0, 2)), np.zeros(0)

    # ------------------------------------------------------------------ drawing

    def draw(self, canvas: Any) -> None:
        """VFF's overlay plus pockets, mouths, the virtual obstacle and the virtual goals."""
        for pocket in self.pockets:
            canvas.polygon(list(pocket.polygon.exterior.coords), (230, 159, 0, 50))
            canvas.line(pocket.mouth[0], pocket.mouth[1], (230, 159, 0), width_px=2)
        for opening in self.openings:
            canvas.line(opening.segment[0], opening.segment[1], (86, 180, 233), width_px=1)
        plan = self.plan
        if plan is not None:
            if plan.virtual_obstacle is not None and self.target_index == 0:
                a, b = plan.virtual_obstacle.segment
                canvas.line(a, b, (204, 0, 102), width_px=4)
            chain = [plan.robot, *plan.virtual_goals, plan.goal]
            canvas.polyline(chain, (204, 121, 167, 140), width_px=1)
            for k, vg in enumerate(plan.virtual_goals):
                colour = (204, 121, 167) if k >= self.target_index else (180, 180, 180)
                canvas.marker(vg, colour, size_px=6, shape="o")
                canvas.text((vg[0] + 0.15, vg[1] + 0.15), f"VG{k + 1}", colour, size_px=13)
        super().draw(canvas)


def _summary(plan: HVFFPlan) -> PlanSummary:
    """``plan``'s virtual goals and virtual obstacle, as the benchmark draws them."""
    segment = None
    if plan.virtual_obstacle is not None:
        (ax, ay), (bx, by) = plan.virtual_obstacle.segment
        segment = ((float(ax), float(ay)), (float(bx), float(by)))
    return PlanSummary(
        virtual_goals=tuple((float(x), float(y)) for x, y in plan.virtual_goals),
        virtual_obstacle_segment=segment,
    )
