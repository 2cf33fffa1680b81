"""``vgraph-vff``: the shortest visibility-graph path on the known map, followed by VFF.

The baseline that isolates what HVFF's trap handling adds. It plans as HVFF's Virtual Goal
Concept does (Section 4.1.4.2: the shortest path on the
:class:`~hvff_gym.planning.visibility.VisibilityGraph` of the known obstacles inflated by
the clearance ``d``, through :func:`~hvff_gym.policies.hvff.vgc.virtual_goal_chain`) and
follows the path's vertices with plain VFF (:class:`~hvff_gym.policies.vff.VFFPolicy`,
Models 20-27), always, whether or not a trap lies on the line of sight. What it leaves out
is everything else of HVFF: no Step II survey (pockets, narrow openings, the grid survey),
no Step III trap tests (``I_LS``, ``T_nso``), no virtual obstacle, no grid-fallback path, no
re-plan. So ``vgraph-vff`` against ``hvff-literal`` (which follows the same chain, but only
when a test fires, with the virtual obstacle's push) measures the virtual obstacle and the
trap tests; against ``vff`` it measures the global path.

The rules, each chosen to match ``hvff-literal`` so that the comparison changes one thing:

- **Plan** once, at :meth:`~VGraphVFFPolicy.reset`, from ``info["pose"]`` to
  ``info["goal"]`` (again only if ``info["goal"]`` changes), on the graph at clearance ``d``
  (:attr:`VGraphVFFParams.vertex_clearance_m`, one robot diameter by default); if that graph
  joins no path, on the graph at the robot radius (the paper's minimum ``d``, the VGC's own
  last resort); if neither does, or the goal is in sight, there are no vertices and the
  policy is VFF to the goal. Unknown obstacles are met through the sensors, as by VFF. With
  ``--hide-map`` the known map is empty, so the goal is always in sight: ``vff``.
- **Follow**: VFF's attraction pulls toward the current vertex. It counts as reached within
  :attr:`VGraphVFFParams.vertex_reached_m` of the robot's centre; every
  :attr:`VGraphVFFParams.sight_check_every` steps the farthest later vertex, or the goal,
  that the robot sees keeping the clearance ``d`` from the known obstacles
  (:class:`~hvff_gym.planning.visibility.FreeSpace`) becomes the target, skipping the ones
  before it. The real goal is the last target.

Its counter (:meth:`VGraphVFFPolicy.episode_counters`) is ``planner_steps``, the steps
steered toward a graph vertex rather than the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from hvff_gym.envs.known_map import KnownMap
from hvff_gym.planning.visibility import FreeSpace, VisibilityGraph
from hvff_gym.policies.base import Info, Information, Planner, PlanSummary
from hvff_gym.policies.hvff.policy import HVFFParams
from hvff_gym.policies.hvff.vgc import virtual_goal_chain
from hvff_gym.policies.vff import Vector, VFFParams, VFFPolicy


@dataclass(frozen=True)
class VGraphVFFParams:
    """Parameters of :class:`VGraphVFFPolicy`; the defaults are ``hvff-literal``'s
    (:class:`~hvff_gym.policies.hvff.policy.HVFFParams`), read from there.

    Attributes:
        vff: The underlying VFF's parameters (section 3.1).
        vertex_clearance_m: Clearance ``d`` of the graph's vertices from every known
            obstacle and wall [m], also the clearance a sight line to a later vertex keeps;
            None: one robot diameter (HVFF's virtual-goal clearance).
        vertex_reached_m: A vertex counts as reached within this distance of the robot's
            centre [m] (HVFF's ``virtual_goal_reached_m``, 0.5).
        sight_check_every: Check every this many steps whether a later vertex or the goal
            is in sight (HVFF's, 2).
    """

    vff: VFFParams = field(default_factory=VFFParams)
    vertex_clearance_m: float | None = HVFFParams.virtual_goal_clearance_m
    vertex_reached_m: float = HVFFParams.virtual_goal_reached_m
    sight_check_every: int = HVFFParams.sight_check_every

    def __post_init__(self) -> None:
        if not isinstance(self.vff, VFFParams):
            raise TypeError(
                f"VGraphVFFParams.vff must be a VFFParams, got {type(self.vff).__name__}"
            )
        d = self.vertex_clearance_m
        if d is not None and not (isinstance(d, (int, float)) and math.isfinite(d) and d > 0):
            raise ValueError(
                f"VGraphVFFParams.vertex_clearance_m must be a number > 0 or None, got {d!r}"
            )
        r = self.vertex_reached_m
        if not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ValueError(
                f"VGraphVFFParams.vertex_reached_m must be a finite number > 0, got {r!r}"
            )
        every = self.sight_check_every
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(
                f"VGraphVFFParams.sight_check_every must be an int >= 1, got {every!r}"
            )


class VGraphVFFPolicy(VFFPolicy):
    """VFF pulled along the known map's shortest visibility-graph path (``vgraph-vff``).

    See the module docstring for the rules and why they are ``hvff-literal``'s.

    Args:
        known_map: The a-priori map (known obstacles only).
        params: Tuning; see :class:`VGraphVFFParams`.

    Attributes:
        vgraph_params: The parameters (``params`` holds the VFF ones).
        graph: The visibility graph at clearance ``d`` (built once per map).
        vertices: The current path's vertices, in the order the robot visits them.
        target_index: Index of the current vertex; ``len(vertices)`` once the goal is it.
        planner_steps: Steps of this episode steered toward a vertex.
    """

    name = "vgraph-vff"
    information: ClassVar[Information] = "known-map"
    planner: ClassVar[Planner] = "global"

    def __init__(self, known_map: KnownMap, params: VGraphVFFParams | None = None) -> None:
        params = self.checked_params(params, VGraphVFFParams)
        super().__init__(known_map, params.vff)
        self.vgraph_params = params
        self.graph = VisibilityGraph.from_scene(
            known_map.scene(), clearance_m=params.vertex_clearance_m
        )
        self._radius_graph: VisibilityGraph | None = None  # built if the first joins nothing
        self.sight = FreeSpace(
            [o.polygon for o in known_map.obstacles], known_map.size_m, self.graph.clearance_m
        )
        self.vertices: tuple[Vector, ...] = ()
        self.target_index = 0
        self.planner_steps = 0
        self._goal: Vector | None = None
        self._sight_targets = np.zeros((0, 2))
        self._steps = 0

    # ------------------------------------------------------------------ planning

    def _path(self, robot: Vector, goal: Vector) -> tuple[Vector, ...]:
        """The vertices of the shortest path at clearance ``d``, else at the radius; ()."""
        chain = virtual_goal_chain(self.graph, robot, goal)
        if chain is None:
            if self._radius_graph is None:
                self._radius_graph = VisibilityGraph.from_scene(
                    self.known_map.scene(), clearance_m=self.known_map.robot_radius_m
                )
            chain = virtual_goal_chain(self._radius_graph, robot, goal)
        return () if chain is None else chain.virtual_goals

    def _plan(self, robot: Vector, goal: Vector) -> None:
        self._goal = goal
        self.vertices = self._path(robot, goal)
        self.target_index = 0
        # The sight lines' far ends: the vertices (graph nodes, already at clearance d) and
        # the goal, pushed out of the clearance band once here.
        self._sight_targets = np.array(
            [*self.vertices, self.sight.pushed_out(goal)], dtype=np.float64
        ).reshape(-1, 2)

    # ------------------------------------------------------------------ Policy API

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """New episode: an empty grid, the path planned from the start pose to the goal."""
        super().reset(observation, info, seed=seed)
        self._steps = 0
        self.planner_steps = 0
        x, y, _ = info["pose"]
        gx, gy = info["goal"]
        self._plan((float(x), float(y)), (float(gx), float(gy)))

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """VFF toward the current vertex (or the goal)."""
        self._steps += 1
        return super().act(observation, info)

    def current_target(self, observation: np.ndarray, info: Info) -> Vector:
        """The current vertex, advanced when reached or when a later one is in sight."""
        gx, gy = info["goal"]
        goal = (float(gx), float(gy))
        x, y, _ = info["pose"]
        robot = (float(x), float(y))
        if goal != self._goal:  # no reset, or a new goal: plan now
            self._plan(robot, goal)
        vertices = self.vertices
        reach = self.vgraph_params.vertex_reached_m
        while (
            self.target_index < len(vertices)
            and math.dist(robot, vertices[self.target_index]) < reach
        ):
            self.target_index += 1
        if (
            self.target_index < len(vertices)
            and self._steps % self.vgraph_params.sight_check_every == 0
        ):
            later = self._sight_targets[self.target_index + 1 :]
            seen = self.sight.visible_from(robot, later, targets_clear=True)
            if seen.any():
                self.target_index += 1 + int(np.flatnonzero(seen)[-1])
        if self.target_index >= len(vertices):
            return goal
        self.planner_steps += 1
        return vertices[self.target_index]

    def episode_counters(self) -> dict[str, int]:
        """``planner_steps``: the steps of this episode steered toward a graph vertex."""
        return {"planner_steps": self.planner_steps}

    def plan_summary(self) -> PlanSummary | None:
        """The path's vertices, as the figures draw virtual goals; None before a plan."""
        if self._goal is None:
            return None
        return PlanSummary(virtual_goals=tuple((float(x), float(y)) for x, y in self.vertices))

    # ------------------------------------------------------------------ drawing

    def draw(self, canvas: Any) -> None:
        """VFF's overlay plus the path through the vertices (grey once passed)."""
        if self._goal is not None:
            canvas.polyline([*self.vertices, self._goal], (86, 180, 233, 140), width_px=1)
            for k, vertex in enumerate(self.vertices):
                colour = (86, 180, 233) if k >= self.target_index else (180, 180, 180)
                canvas.marker(vertex, colour, size_px=6, shape="o")
        super().draw(canvas)
